"""Importers: read models written by other tools into the project's network language.

``sns_compiler.importers.animatlab`` reads AnimatLab 2 projects (``.aproj``) and standalone
simulations (``.asim``) and writes one network YAML per neural module, with a coverage report of
what could and could not be mapped.
"""
