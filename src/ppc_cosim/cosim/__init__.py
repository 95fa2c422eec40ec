"""Orchestration: everything that runs FMUs rather than being one.

Opening and checking FMU files, building them, scenario files, the FMPy
master and the other engines, CSV results and metrics, figures, sweeps,
studies and exports. None of it ships inside an FMU.
"""
