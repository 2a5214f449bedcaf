"""The companion's MAVLink link to the autopilot (issue 3).

connection  -- the pymavlink connection, identities, heartbeat, link loss, reboot detection
telemetry   -- messages -> validated VesselState
mission     -- mission download state machine, parsing to companion.state.Mission, hashing
actuators   -- PWM mapping and the `direct` / `guided` output paths
supervisor  -- the pure engage/disengage rules and the failsafe parameter check
reporting   -- STATUSTEXT and NAMED_VALUE_FLOAT to the operator
tlog        -- .tlog recording of both directions
settings    -- the typed `link` section of config/companion.yaml
"""

import os

os.environ["MAVLINK20"] = "1"  # MAVLink 2, set before any submodule imports pymavlink (reference sec. 6.3)
