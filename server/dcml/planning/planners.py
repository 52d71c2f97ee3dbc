"""What the planner accepts as run options: the planners offered and the bounds of a seed and a
time limit (checked by `plan`, and by the scenario layer's `[plan]` reader, which imports them)."""

#: The planners offered; `sst` and `pdst` only where the installed OMPL constructs them, the Syclop ones
#: (OMPL's SyclopRRT and SyclopEST over a grid of the workspace) only on the C++ engine.
PLANNERS = ("kpiece", "rrt", "est", "sst", "pdst", "syclop-rrt", "syclop-est")
#: The planners the Python wheel cannot run: its bindings construct SyclopRRT over a Python subclass of
#: GridDecomposition, but pass `project`'s output vector by copy, so every state lands in region 0.
CPP_ONLY = ("syclop-rrt", "syclop-est")
MAX_SEED = 2**31 - 1
#: A day: a longer time limit is a mistake, not a plan (Ctrl-C stops a plan early anyway).
MAX_TIME_LIMIT = 86_400.0
