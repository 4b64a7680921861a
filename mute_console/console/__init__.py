"""The operator console's headless logic (no viser): session, scrubbing, replanning, replay, noise maps.

The viser adapters in ``scene/`` and ``panels/`` only read and write a
:class:`~mute_console.console.session.ConsoleSession` and its
:class:`~mute_console.sim.state.TwinState`; everything they show is
computed here, so it is testable without a browser.
"""
