"""tubeclimb: hierarchical motion planning for a quadruped crawling on a steam-generator tube sheet.

Layers, each importing only from the ones above it in this list:

- ``tubeclimb.config``: YAML schemas (pydantic) and one-line config errors.
- ``tubeclimb.plate``: tube-sheet lattices, outlines, plugging maps, keep-out zones.
- ``tubeclimb.robot``: the HIT_Spibot-like quadruped, kinematics, PyBullet checks, workspace.
- ``tubeclimb.planners``: base motion (cvxpy / Clarabel / KKT), base turning (TOPSIS), search.
- ``tubeclimb.env``: the gait-planning MDP as gymnasium environments.
- ``tubeclimb.agents``: MD3QN and its variants on stable-baselines3.
- ``tubeclimb.experiments``: training, evaluation, ablations, tables and plots.

Units everywhere: millimetres and radians.
"""

__version__ = "0.1.0"
