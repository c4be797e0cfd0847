"""Experiments: train and evaluate agents on TubeClimb tasks, RL-Zoo style run folders.

- :func:`tubeclimb.experiments.train.train`: ``tubeclimb train``.
- :func:`tubeclimb.experiments.evaluate.evaluate_run`: ``tubeclimb evaluate``.
- :mod:`tubeclimb.experiments.metrics`: the paper's metrics, one definition for all methods.
"""
