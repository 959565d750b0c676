"""control.viz: pictures of what happened, drawn from logs only (layer L3).

:mod:`~control.viz.playback` replays a log in meshcat (a live local server, or one
self-contained HTML page), :mod:`~control.viz.plots` draws the thesis-style figures with
matplotlib, and :mod:`~control.viz.server` is the meshcat server bound to one address.  Import
the submodule you need.
"""

__all__: list[str] = []
