"""The fibersim web app: a live fiber in the browser.

``fibersim-app`` / ``python -m app`` starts it (``app.server.main``). Modules:

- ``app.presets``: the settings record and the paper's cases;
- ``app.sim``: the simulation (a ``fibersim.simulate.Stepper`` behind a command queue);
- ``app.scene``, ``app.panels``: the 3-D scene and pure drawing helpers (SVG, HTML);
- ``app.session``: one session (simulation, scene, controls, readouts, exports, frame loop)
  on a ``gui``/``scene`` pair, the server's or one browser's;
- ``app.controls``: the GUI, built tab by tab, each callback beside its widget;
- ``app.render``: the frame loop (simulated time against the render deadline);
- ``app.readouts``: the readout table, the projections and the orbit plots;
- ``app.visitors``: a session per browser tab (cap, idle pause, watchers) or one presenter
  session (``--shared``);
- ``app.camera``: views that frame the scene; ``app.exercise``: "Name that motion";
- ``app.wsclient``: a browser-less viser client (tests, the load benchmark);
- ``app.server``: ``FiberApp`` (a session on the server's own GUI) and the command line;
- ``app.export``, ``app.recording``, ``app.gallery``: files for download and the classroom.

``app`` imports ``fibersim``; ``fibersim`` never imports ``app``.
"""
