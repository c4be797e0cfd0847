"""The compiled (numba) twins of the environment's numpy reference code, one module per domain.

Why compiled code at all: the numpy route needs ~10^2 numpy calls of a few microseconds each per
step, whatever the work; the environment must run thousands of steps per second. Each function
here computes what its reference computes, with the same formulas in the same operation order,
so the two routes agree to the last bit or so (the tests compare them on many states). A
compiled twin carries its reference's name with the suffix ``_nb``
(``tubeclimb.geometry.triangle_margin`` / :func:`.support.triangle_margin_nb`).

Modules, in the order a landing is checked:

- :mod:`.jit`: the ``no_refcount`` decorator and the shared rounding slack;
- :mod:`.layout`: the array layouts the compiled functions share, as named structures;
- :mod:`.stance`: stance feasibility from the per-leg tables (``TableFeasibility.feasible``);
- :mod:`.collisions`: the exact leg-leg test (``TableFeasibility._collide``);
- :mod:`.support`: the stable region, its projection and grid snap (:mod:`tubeclimb.env.support`),
  the stability margin (``triangle_margin``);
- :mod:`.base_path`: the base motion of one landing (``BaseMotionPlanner.plan_batch``);
- :mod:`.landing`: stages 4-6 of every candidate (``LandingOracle.landing_geometry``), but
  for the swing test, which only a keep-out zone can fail (the kernel never runs near one);
- :mod:`.table`: stages 1-3 and the result arrays of a landing table;
- :mod:`.memo_key`: destination and memo key of a state, memo entries;
- :mod:`.start`: start placement and nominal holes (``EpisodeSampler``);
- :mod:`.step`: the per-step numbers and the observation vector;
- :mod:`.kernel_geometry`: the arrays above gathered once per task;
- :mod:`.oracle`, :mod:`.sampler`: the compiled routes of the landing oracle and of the
  episode sampler, chosen once where the world is built (:mod:`tubeclimb.env.world`).

Compiled once per machine (``cache=True``). The environment always imports :mod:`.step`, so
numba is loaded with :mod:`tubeclimb.env` whichever route a task takes.
"""
