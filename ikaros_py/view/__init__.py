"""The live page: watch and steer a running graph in the browser, or replay a recording.

``ikaros-py run GRAPH --serve`` and ``ikaros-py view RUN_DIR`` serve the same page
(``static/``: plain HTML, JavaScript and CSS, nothing fetched from elsewhere) and the
same HTTP/JSON API (``app.py``).  ``bridge.py`` connects the page to a running graph
without ever making the tick loop wait; ``recording_view.py`` puts a recording behind the API.
Needs the optional extra ``view`` (starlette, uvicorn); importing this package does not.
"""
