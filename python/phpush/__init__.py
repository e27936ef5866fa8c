"""phpush from Python: persistent-homology push planning for reaching through
shelf clutter.

    import numpy as np, phpush
    scene = phpush.load_scene("scenes/fig1/fig1.json")
    report = phpush.solve(scene, planner="phis+")
    print(report.success, [a.primitive for a in report.actions])
    dgm = phpush.h0(np.random.rand(100, 2))   # as ripser(X, maxdim=0)["dgms"][0]

Planning and simulation run in Rust with the GIL released. Bad input raises
ValueError (or OSError for a file) with the same message the CLI prints.
"""

from ._native import (
    Action,
    Report,
    Scene,
    __version__,
    bench,
    export,
    h0,
    inspect,
    load_scene,
    planners,
    solve,
)

__all__ = [
    "Action",
    "Report",
    "Scene",
    "__version__",
    "bench",
    "export",
    "h0",
    "inspect",
    "load_scene",
    "planners",
    "solve",
]
