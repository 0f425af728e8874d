"""Verification cases, model-vs-FEA-vs-experiment comparison, reports and the ``pasoro`` CLI.

The only package that imports all the others (see DESIGN.md).
"""
