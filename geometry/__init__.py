"""Parametric FAU / FAE / robot solids, molds and wax cores, and tagged FEA meshes.

May use ``model``'s parameter types; nothing else of pasoro. Units: mm.
"""
