"""The HTTP routes Ikaros's own clients use (``API/API.md``, ``API/PythonClient/ikaros_client.py``).

Served only by the Ikaros command line (``ikaros-py -wPORT FILE.ikg``, ikaros_cli.py), on
the page's server and behind its checks (loopback Host headers, or a token off loopback):
they are state-changing GETs, as Ikaros has them, so no other command serves them.

======================================  ==================================================
``GET /network``                        the network: modules, connections (with delays)
``GET /step``                           run one tick, then pause; reply with ``tick``, ``time``
``GET /play`` ``/pause`` ``/realtime``  run flat out / pause / run in real time
``GET /stop``                           end the run; the server stays up (as Ikaros's)
``GET /quit``                           end the run and the process (exit 0)
``GET /json/PATH``                      ``{"path", "shape", "value"}`` of an output or parameter
``GET /control/PATH?value=&x=&y=``      set a parameter, or element x (column), y (row) of a
                                        matrix parameter; any parameter, between two ticks
======================================  ==================================================

PATH is Ikaros's dotted path; its first part may be the root group's name
(``Demo.Gen.OUTPUT`` and ``Gen.OUTPUT`` are the same output). The replies of the
state routes are Ikaros's status object: ``state`` (1 stopped, 2 paused, 3 playing,
4 real time), ``tick`` (ticks run), ``time`` (tick * tick duration, s), ``data``, ``log``.
"""
from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
from starlette.responses import JSONResponse
from starlette.routing import Route

from ..errors import GraphError
from ..parameters import ConversionError, RawText
from .bridge import LiveBridge, _nulls

STOPPED, PAUSED, PLAYING, REALTIME = 1, 2, 3, 4


class ControlEdit:
    """A ``/control`` request queued for the loop: parameter ``key`` (INSTANCE.PARAM) to ``value``."""

    __slots__ = ("key", "value", "x", "y")

    def __init__(self, key: str, value, x=None, y=None):
        self.key, self.value, self.x, self.y = key, value, x, y


class IkarosBridge(LiveBridge):
    """The live bridge with what Ikaros's routes add: any parameter set between ticks, and /quit."""

    def __init__(self, runtime, **kwargs):
        super().__init__(runtime, **kwargs)
        self.quit_requested = threading.Event()

    def _apply_edits(self, rt):
        mine = [e for e in self._edits if isinstance(e[0], ControlEdit)]
        if mine:
            self._edits = [e for e in self._edits if not isinstance(e[0], ControlEdit)]
            for edit in mine:
                try:
                    edit[1] = apply_control(rt, edit[0])
                except GraphError as exc:
                    edit[2] = exc.message
                edit[3] = True
            self._cond.notify_all()
        super()._apply_edits(rt)

    def quit(self):
        self.control({"action": "stop"})
        self.stop_reason = "quit over HTTP"
        self.quit_requested.set()


def resolve(rt, path: str) -> str:
    """Ikaros's dotted ``path`` as our name (the root group's name in front is optional)."""
    known = set(rt.built.outputs) | {f"{m}.{p}" for m, mod in rt.built.modules.items() for p in type(mod).parameters}
    if path in known:
        return path
    head, _, rest = path.partition(".")
    if rest in known:
        return rest
    raise KeyError(path)


def apply_control(rt, edit: ControlEdit):
    """Set a parameter (or one element of an array one) in the loop's thread; GraphError if refused."""
    try:
        key = resolve(rt, edit.key)
    except KeyError:
        raise GraphError(f"Parameter '{edit.key}' could not be found.") from None
    inst, _, pname = key.rpartition(".")
    mod = rt.built.modules.get(inst)
    if mod is None or pname not in type(mod).parameters:
        raise GraphError(f"Parameter '{edit.key}' could not be found.")
    decl = type(mod).parameters[pname]
    old = mod.__dict__.get(pname)
    try:
        if decl.type == "array" or (decl.type == "list" and (edit.x is not None or edit.y is not None)):
            arr = np.array(old, dtype=float)
            number = float(edit.value) if edit.value not in (None, "") else 1.0   # Ikaros's default value
            x, y = int(edit.x or 0), int(edit.y or 0)
            if arr.ndim <= 1:
                arr.reshape(-1)[x] = number
            elif arr.ndim == 2:
                arr[y, x] = number
            else:
                raise GraphError("Higher-dimensional matrix parameters are not supported by /control.")
            new = decl.convert(arr.tolist() if decl.type == "list" else arr)
        else:
            if edit.value is None:
                raise GraphError(f"/control/{edit.key} needs ?value=")
            new = decl.convert(RawText(edit.value))
    except (ConversionError, ValueError, IndexError) as exc:
        raise GraphError(f"parameter '{key}' {exc}") from None
    if isinstance(old, np.ndarray) and np.shape(new) != old.shape:
        raise GraphError(f"parameter '{key}' keeps its shape {old.shape} while running")
    mod.__dict__[pname] = new
    try:
        mod.parameters_changed({pname})
    except GraphError:
        mod.__dict__[pname] = old
        mod.parameters_changed({pname})
        raise
    return {key: new.tolist() if isinstance(new, np.ndarray) else new}


def status(bridge: LiveBridge, data: dict | None = None) -> dict:
    """Ikaros's status reply (DoSendData): the run's state, tick and time."""
    rt = bridge.rt
    if bridge.finished or bridge.state == "stopped":
        state = STOPPED
    elif bridge.state == "paused":
        state = PAUSED
    else:
        state = REALTIME if bridge.realtime else PLAYING
    tick = rt.clock.tick
    return {"file": Path(str(rt.graph.path)).stem, "debug": False, "state": state, "tick": tick,
            "time": tick * rt.clock.dt, "tick_duration": rt.clock.dt, "data": data or {}, "log": [],
            "has_data": 1}


def _value_json(value):
    if isinstance(value, np.ndarray):
        return list(value.shape), _nulls(value.tolist())
    if isinstance(value, (bool, int, float)) and not isinstance(value, np.ndarray):
        return [], [[_nulls(float(value))]]       # Ikaros writes a number parameter as a 1x1 matrix
    if isinstance(value, (list, tuple)):
        return [len(value)], list(value)
    return [], value


def ikaros_routes(bridge: IkarosBridge) -> list:
    """The starlette Routes above, over ``bridge`` (mount with ``make_app(..., extra_routes=)``)."""

    def controls(*commands):
        """A route running the bridge commands in order; 409 with the reason if one is refused."""
        def handler(request):
            try:
                for command in commands:
                    bridge.control(command)
            except ValueError as exc:
                return JSONResponse(dict(status(bridge), error=str(exc)), status_code=409)
            return JSONResponse(status(bridge))
        return handler

    def control_action(action, **extra):
        return controls({"action": action, **extra})

    leave_realtime = controls({"action": "realtime", "on": False}, {"action": "play"})
    just_play = controls({"action": "play"})

    def play(request):                      # Ikaros's /play runs as fast as it can
        return (leave_realtime if bridge.realtime else just_play)(request)
    realtime = controls({"action": "realtime", "on": True}, {"action": "play"})

    def quit_(request):
        bridge.quit()
        return JSONResponse(status(bridge))

    def network(request):
        return JSONResponse(dict(bridge.graph(), file=status(bridge)["file"]))

    def json_value(request):
        path = request.path_params["path"]
        rt = bridge.rt
        try:
            name = resolve(rt, path)
        except KeyError:
            return JSONResponse({"error": f"Value \"{path}\" could not be found"}, status_code=404)
        if name in rt.built.outputs:
            _, values, _ = bridge.outputs([name])
            shape, value = list(values[name].shape), _nulls(values[name].tolist())
        else:
            inst, _, pname = name.rpartition(".")
            with bridge._cond:                  # parameters change only between ticks, under this lock
                shape, value = _value_json(rt.built.modules[inst].__dict__.get(pname))
        return JSONResponse({"path": path, "shape": shape, "value": value})

    def control(request):
        q = request.query_params
        edit = ControlEdit(request.path_params["path"], q.get("value"), q.get("x"), q.get("y"))
        try:
            bridge.set_params(edit)
        except GraphError as exc:
            return JSONResponse(dict(status(bridge), error=exc.message), status_code=400)
        return JSONResponse(status(bridge))

    return [
        Route("/network", network),
        Route("/step", control_action("step")),
        Route("/pause", control_action("pause")),
        Route("/stop", control_action("stop")),
        Route("/play", play),
        Route("/realtime", realtime),
        Route("/quit", quit_),
        Route("/json/{path:path}", json_value),
        Route("/control/{path:path}", control),
    ]
