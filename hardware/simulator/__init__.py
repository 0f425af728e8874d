"""The firmware on a simulated rig: pneumatics, platform response, sensors, faults, serving.

``sim_hal.SimHal`` implements the firmware's HAL on a simulated plant; ``server`` runs it in
real time behind a pseudo-terminal and/or TCP on 127.0.0.1 with seeded fault injection;
``process.simulator_process`` serves it in a child process (``serve``) for a block.
"""
