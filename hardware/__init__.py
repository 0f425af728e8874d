"""Rig acquisition: protocol, firmware logic, simulator, safety and durable recording.

Depends on ``model`` at most (the simulator's physics). Units inside: mm, N, MPa, s; the
rig protocol speaks kPa and degrees (see PROTOCOL.md).
"""
