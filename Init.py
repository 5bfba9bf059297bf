# FreeCAD runs this file (exec, ``__file__`` undefined) at start-up, GUI or not.
# Kept thin on purpose: the package ``freecad_origami`` is importable because FreeCAD puts
# this Mod folder on sys.path; nothing is imported here so start-up stays fast.
