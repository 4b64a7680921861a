"""File formats and feeds: plan files, the plan cache, twin recordings, the step log, AIS files and
the live AIS UDP feed, and the route exports for the bridge (RTZ, GPX) (``docs/io.md``).

Domain packages (acoustics, data, whales, planning, sim, plots) never import
this package; the CLI, the console and the ROS nodes combine its readers and
writers with them.
"""
