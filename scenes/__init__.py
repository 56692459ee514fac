"""Built-in presets (TOML) and MuJoCo scenes (MJCF), installed as ``cortexsim.scenes``.

Data only: :mod:`cortexsim.catalog` finds presets here by name.
"""
