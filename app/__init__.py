"""The fibersim web app (issue 7): a live fiber in the browser.

``fibersim-app`` / ``python -m app`` starts it (``app.server.main``). Modules:

- ``app.presets``: the settings record and the paper's cases;
- ``app.sim``: the simulation (a ``fibersim.simulate.Stepper`` behind a command queue);
- ``app.scene``, ``app.panels``: the 3-D scene and the 2-D panels;
- ``app.server``: the viser GUI and the simulation thread;
- ``app.export``, ``app.recording``, ``app.gallery``: files for download and the classroom.

``app`` imports ``fibersim``; ``fibersim`` never imports ``app``.
"""
