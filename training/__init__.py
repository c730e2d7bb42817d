"""Motion Lab training package: data preparation, models, IK priors, export.

Run as `python -m training <command>`; `python -m training --help` lists the commands.
"""
