"""The middleware settings that let the recorder lose nothing: a Fast DDS profile for cableloop's
own processes (see ``fastdds_profile.xml`` beside this file for the figures and the reason)."""
from __future__ import annotations

import os
from pathlib import Path

FASTDDS_PROFILE = Path(__file__).with_name("fastdds_profile.xml")
_PROFILE_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
_FAST_DDS = ("rmw_fastrtps_cpp", "rmw_fastrtps_dynamic_cpp")


def use_fastdds_profile() -> bool:
    """Make :data:`FASTDDS_PROFILE` this process's Fast DDS default profile (inherited by the
    processes it starts), when discovery is limited to this host
    (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, cableloop's default) and unless the user set a
    profile file of their own or runs another middleware. Takes effect for participants created afterwards (Fast DDS reads the file when
    its first participant is created). Returns whether it was set."""
    if any(os.environ.get(k) for k in _PROFILE_VARIABLES):
        return os.environ.get(_PROFILE_VARIABLES[0]) == str(FASTDDS_PROFILE)
    if os.environ.get("RMW_IMPLEMENTATION", _FAST_DDS[0]) not in _FAST_DDS:
        return False
    if os.environ.get("CABLELOOP_FASTDDS_PROFILE", "1") == "0":  # opt-out
        return False
    # the profile keeps UDP on the loopback interface: only for the range that promises that
    # (cableloop's default); a multi-host set-up keeps the middleware's own configuration
    if os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "").upper() != "LOCALHOST":
        return False
    os.environ[_PROFILE_VARIABLES[0]] = str(FASTDDS_PROFILE)
    return True
