"""Whole motions ("missions") of the robot on a tube sheet: plan files, building, validation.

Why a new top-level package rather than a module of ``tubeclimb/planners``: a whole-path plan
joins every layer below it. It is built from stances that the gait environment
(``tubeclimb/env``) produces when played with a policy (``tubeclimb/agents``) or a search
planner (``tubeclimb/planners``), it names the plate (``tubeclimb/plate``) and the robot
(``tubeclimb/robot``), and it is validated with the PyBullet checker of the robot layer. The
planners package sits below the environment (the environment uses its base motion planner), so
code that uses the environment cannot live there without a cycle; ``tubeclimb/experiments`` is
about training runs and their folders. ``mission`` sits above env and agents, beside
experiments, and nothing below imports it.

- :mod:`~tubeclimb.mission.schema`: the versioned plan model and its exported JSON Schema;
- :mod:`~tubeclimb.mission.io`: loading (JSON only, never pickle) and saving plans;
- :mod:`~tubeclimb.mission.builder`: stances to events and keyframe joint angles;
- :mod:`~tubeclimb.mission.play`: stances from the gait environment and a policy;
- :mod:`~tubeclimb.mission.validate`: the PyBullet replay with its first violation;
- :mod:`~tubeclimb.mission.draw`: the PNG, the GIF and the PyBullet replay frames.

Units: mm and rad.
"""
