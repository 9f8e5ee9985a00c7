"""Trials as tasks: the paper's cases and a user's sweeps, on local processes or a Dask cluster.

tasks   one trial (or one table computation) as a picklable, content-keyed description
cache   finished trials on disk, keyed by the task and the package's code, so a run resumes
engine  runs a list of tasks in-process, on local worker processes or on a Dask scheduler, and
        returns the results in task order (never completion order), with one progress bar
sweep   a user's grid (learner settings x seeds x cases) from YAML or Python, on the engine
"""
