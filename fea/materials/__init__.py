"""Material models' parameters, the material library and material fitting."""

from fea.materials.library import available_materials, get_material
from fea.materials.spec import LinearElasticMaterial, Material, YeohMaterial

__all__ = [
    "LinearElasticMaterial",
    "Material",
    "YeohMaterial",
    "available_materials",
    "get_material",
]
