"""QGroundControl ``.plan`` files (JSON, modelling notes section 9), written as QGroundControl's own loader reads
them: ``PlanMasterController`` (``fileType`` "Plan", ``version`` 1, ``groundStation``; ``mission``, ``geoFence``
and ``rallyPoints`` objects), ``MissionController::_loadJsonMissionFileV2`` (``plannedHomePosition`` with an
altitude, ``items``, ``firmwareType``, ``vehicleType``, ``cruiseSpeed``, ``hoverSpeed``), ``MissionItem::load``
(``type`` "SimpleItem", ``frame``, ``command``, seven ``params``, ``autoContinue``, ``doJumpId``) and
``SimpleMissionItem::load`` (``Altitude``, ``AltitudeMode`` and ``AMSLAltAboveTerrain`` on items with a position)."""
from __future__ import annotations

import json
from pathlib import Path

from gekko_models.validation import positive

from paper_repro.field.autopilot import FIRMWARES
from paper_repro.field.export.mission import FRAME_MISSION, MissionRoute
from paper_repro.fileio import atomic_write_text

VEHICLE_QUADROTOR = 2           # MAV_TYPE_QUADROTOR
ALTITUDE_MODE_RELATIVE = 1      # QGroundControlQmlGlobal::AltitudeModeRelative (MAV_FRAME_GLOBAL_RELATIVE_ALT)


def plan_dict(route: MissionRoute, hover_speed: float | None = None) -> dict:
    """The QGroundControl plan of ``route`` (modelling notes section 9). ``cruiseSpeed`` is the route's speed (per-leg
    speeds: the first leg's) and ``hoverSpeed`` (multirotor time estimates) defaults to it: both only feed QGC's
    time estimates; the vehicle flies the speed of the route's DO_CHANGE_SPEED items. Every parameter is a finite
    number (no null)."""
    v = route.cruise_legs[0].speed_mps if route.speed_mps is None else route.speed_mps
    hv = v if hover_speed is None else positive(hover_speed, "hover speed")
    items = []
    for k, it in enumerate(route.items, start=1):
        item = {"type": "SimpleItem", "autoContinue": True, "command": it.command, "doJumpId": k,
                "frame": it.frame, "params": [*it.params, it.lat, it.lon, it.alt]}
        if it.frame != FRAME_MISSION:        # items with a position carry QGC's altitude fields
            item.update({"Altitude": it.alt, "AltitudeMode": ALTITUDE_MODE_RELATIVE, "AMSLAltAboveTerrain": None})
        items.append(item)
    return {"fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
            "mission": {"version": 2, "firmwareType": FIRMWARES[route.options.firmware].autopilot,
                        "vehicleType": VEHICLE_QUADROTOR, "cruiseSpeed": v, "hoverSpeed": hv,
                        "plannedHomePosition": list(route.home), "items": items},
            "geoFence": {"circles": [], "polygons": [], "version": 2},
            "rallyPoints": {"points": [], "version": 2}}


def write_plan(path: str | Path, route: MissionRoute, hover_speed: float | None = None) -> Path:
    """Write :func:`plan_dict` to ``path`` as indented JSON (atomically)."""
    return atomic_write_text(path, json.dumps(plan_dict(route, hover_speed), indent=4) + "\n")
