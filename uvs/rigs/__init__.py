"""Rigs: your own camera and robot, which uvs servos through a small contract.

A rig is any object with ``axes``, ``kinds``, ``grab()`` and ``move(command)`` (see
:mod:`uvs.rigs.contract` and docs/rigs.md). ``contract`` checks one and what it returns,
``driver`` builds one from a spec's ``rig.driver``, ``guard`` stands between the controller and
the rig (step limits, bounds, stale frames, dry runs, the rig's own errors), ``target`` reads the
target image and its landmark designations. The servo never sees more of a rig than its
images, its axes' names and kinds, its joint readings and limits.
"""
