"""The topic contract of the bridge, in one place: names, types, QoS, units, frames, rates, who talks.

Every topic uses a message type from ROS 2 common_interfaces (or rosgraph_msgs for ``/clock``), so
a stock ``ros2 topic echo`` / ``ros2 topic pub`` drives the graph. Machine topics are stamped, in
SI units, with stamps in sim time; the human edge (``/bridge/...``) is in compass degrees.

Axes follow Fossen and the papers: NED, body x forward, y starboard, z down. Heading psi is
measured clockwise from north; positive rudder turns the ship to starboard.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Roles of the processes in the graph (the nodes bringup starts).
PLANT, AUTOPILOT, STABILIZER, RECORDER = "plant", "autopilot", "stabilizer", "recorder"
#: The NMEA 0183 gateway (``bringup --nmea``): the graph's member that talks to chart plotters (``ship_bridge.nmea_gateway``).
NMEA = "nmea"
#: The instruments' node: it reads the plant's true state and publishes what the ship's sensors give (a run with sensors).
SENSORS = "sensors"

from ship_msgs.topic import (INBOUND_DEPTH, INFINITE, PER_STEP, READER_DEPTH, Durability, Qos, Topic,  # noqa: F401 (the contract's names)
                             TypeNotInstalled, message_class)

#: Body-fixed frame, x forward, y starboard, z down (Fossen's b-frame), named with REP-103's suffix for a
#: forward-right-down frame.
BODY_FRAME = "base_link_frd"


def graph_frame(graph_id: str) -> str:
    """``header.frame_id`` of every stamped message of one graph: ``<graph_id>/base_link_frd``.

    The prefix names the graph's frames, as frames are namespaced for several robots; it is no
    identity (anyone can copy it): the graph's own messages carry the run's tag (:mod:`ship_msgs.auth`).
    """
    return f"{graph_id}/{BODY_FRAME}" if graph_id else BODY_FRAME


#: The earth-fixed frame of positions: x north, y east, z down (Fossen's n-frame, REP-103's ``_ned``
#: suffix), origin the scenario's origin, as REP-105's ``odom`` (continuous, no jumps). Routes are given in it.
WORLD_FRAME = "odom_ned"


def world_frame(graph_id: str) -> str:
    """``header.frame_id`` of the plant's odometry: ``<graph_id>/odom_ned``.

    A route (:data:`ROUTE`) may name this frame or plain :data:`WORLD_FRAME`: routes come from users
    (``ros2 topic pub``), who need not know the graph's identity.
    """
    return f"{graph_id}/{WORLD_FRAME}" if graph_id else WORLD_FRAME

CLOCK = Topic(
    "/clock", "rosgraph_msgs/msg/Clock", PLANT, (),
    "sim time, for sim-time tools (no graph node reads it); the log's /clock is written by the recorder from the graph's "
    "states, and the plant publishes it only while an outside reader listens", "", "every control period, before the state of that instant", PER_STEP,
)
STATE = Topic(
    "/ship/state", "sensor_msgs/msg/JointState", PLANT, (AUTOPILOT, STABILIZER, SENSORS, RECORDER, NMEA),
    "name[i] is a degree of freedom or actuator the vessel models; position/velocity in SI: "
    "yaw = gyro heading psi [rad, 0..2pi, NED, clockwise from north] and psi_dot [rad/s]; "
    "rudder = rudder angle [rad, + to starboard turn] and rate [rad/s]; cruise ship adds roll "
    "(phi [rad, + starboard down], p [rad/s]), sway (v [m/s]), fin and pod angles [rad]; both end with "
    "north and east (position [m] in odom_ned, velocity over ground [m/s], current included); effort = the link's tag",
    BODY_FRAME, "every control period (ore carrier 10 Hz sim time)", PER_STEP, signed=True,
)
ODOMETRY = Topic(
    "/ship/odom", "nav_msgs/msg/Odometry", PLANT, (RECORDER,),
    "pose.position x = north, y = east [m], z = 0, in header.frame_id <graph>/odom_ned (NED); orientation = the "
    "body frame's attitude in it (heading psi about z down, roll phi about x forward; no pitch); twist in "
    "child_frame_id <graph>/base_link_frd: linear x = surge u, y = sway v [m/s] through the water, angular x = p, "
    "z = r [rad/s]; covariances zero (simulated truth)",
    WORLD_FRAME, "every control period", PER_STEP,
)
RUDDER_COMMAND = Topic(
    "/autopilot/rudder_command", "sensor_msgs/msg/JointState", AUTOPILOT, (PLANT, RECORDER, NMEA),
    "name = [steering actuator: rudder on the ore carrier, pod on the cruise ship], position = [commanded "
    "angle delta* rad, + turns to starboard]; header.stamp = stamp of the state it answers; effort = the link's tag",
    BODY_FRAME, "one per /ship/state message", PER_STEP, signed=True,
)
STABILIZER_COMMAND = Topic(
    "/stabilizer/command", "sensor_msgs/msg/JointState", STABILIZER, (PLANT, RECORDER),
    "name = [fin, pod], position = [fin angle alpha_c rad, pod angle share delta_c rad]; the plant adds the pod "
    "share to the autopilot's pod command; header.stamp = stamp of the state it answers; effort = the link's tag",
    BODY_FRAME, "one per /ship/state message (cruise ship)", PER_STEP, signed=True,
)
WAVE_ELEVATION = Topic(
    "/ship/wave_elevation", "std_msgs/msg/Float64", PLANT, (RECORDER,),
    "wave elevation at midship [m, + up]; logged at the step's sim time", "", "every control period (cruise ship)", PER_STEP,
)
SET_COURSE = Topic(
    "/autopilot/set_course", "sensor_msgs/msg/JointState", AUTOPILOT, (PLANT, RECORDER, NMEA),
    "name = [course], position = [the course the autopilot steers, rad, 0..2pi, NED, clockwise from north]; "
    "header.stamp = stamp of the order it took (/console/course_order), or of the state at which it engaged on its "
    "own heading or began a route leg; effort = the link's tag",
    BODY_FRAME, "latched; whenever the course steered changes", Qos(depth=1, latched=True), signed=True,
)
COURSE_SETPOINT = Topic(
    "/bridge/course_setpoint", "std_msgs/msg/Float64", "user", (PLANT,),
    "course to steer, compass deg (0 = north, clockwise); any finite value within +/-1e6 wraps to 0..360; the console "
    "(in the plant process) is its one reader: it takes the order or refuses it with an alarm",
    "", "on demand", Qos(depth=100, durability=Durability.VOLATILE),
)
COURSE_ORDER = Topic(
    "/console/course_order", "sensor_msgs/msg/JointState", PLANT, (AUTOPILOT, RECORDER),
    "the console's course in force: name = [course], position = [course ordered, rad, 0..2pi]; header.stamp = sim "
    "time of the order (the scenario's officer, or a user's setpoint as the console took it); effort = the link's tag",
    BODY_FRAME, "latched; on every order (a restarted autopilot reads the course in force from it)",
    Qos(depth=1, latched=True), signed=True,
)
HEADING_DEG = Topic(
    "/bridge/heading", "std_msgs/msg/Float64", PLANT, (RECORDER,),
    "gyro heading, compass deg 0..360 (human edge)", "", "once per sim second",
)
RUDDER_DEG = Topic(
    "/bridge/rudder_angle", "std_msgs/msg/Float64", PLANT, (RECORDER,),
    "steering angle (rudder; pod on the cruise ship), deg, + turns to starboard (human edge)", "", "once per sim second",
)
ROUTE = Topic(
    "/bridge/route", "nav_msgs/msg/Path", "user", (AUTOPILOT, RECORDER),
    "waypoints of a track to follow: poses[i].pose.position x = north, y = east [m] in header.frame_id odom_ned "
    "(or <graph>/odom_ned), 2..1000 waypoints (orientations and stamps ignored); an empty path leaves track mode",
    WORLD_FRAME, "on demand", Qos(depth=10, durability=Durability.VOLATILE),
)
COG_DEG = Topic(
    "/bridge/course_over_ground", "std_msgs/msg/Float64", PLANT, (RECORDER,),
    "course over ground, compass deg 0..360 (human edge)", "", "once per sim second",
)
SOG_KN = Topic(
    "/bridge/speed_over_ground", "std_msgs/msg/Float64", PLANT, (RECORDER,),
    "speed over ground, kn (human edge)", "", "once per sim second",
)
XTE_M = Topic(
    "/bridge/cross_track_error", "std_msgs/msg/Float64", AUTOPILOT, (RECORDER, NMEA),
    "cross-track error to the active leg, m, + to starboard of the track (human edge)", "",
    "once per sim second while a route is followed",
)
ROLL_DEG = Topic(
    "/bridge/roll_angle", "std_msgs/msg/Float64", PLANT, (RECORDER,),
    "roll angle, deg, + starboard down (human edge)", "", "once per sim second, where the vessel models roll",
)

MEASUREMENTS = Topic(
    "/sensors/measurements", "sensor_msgs/msg/JointState", SENSORS, (AUTOPILOT, RECORDER),
    "what the instruments give in this control period, for the controllers: name[i] a channel with a new value, "
    "position[i] the value in SI: heading (gyro compass, rad 0..2pi), rate_of_turn (rad/s), roll (MRU, rad, + starboard "
    "down), roll_rate (rad/s), north, east (GNSS, m in odom_ned), course_over_ground (rad 0..2pi), speed_over_ground "
    "(m/s), speed_through_water (speed log, m/s); a channel without a new value (between samples, a dropout) is not "
    "named; every message also names the actuators' angles (rudder; fin, pod: angle indicators, exact); header.stamp "
    "= stamp of the state measured; effort = the link's tag",
    BODY_FRAME, "one per /ship/state message (a run with sensors)", PER_STEP, signed=True,
)
IMU = Topic(
    "/sensors/imu", "sensor_msgs/msg/Imu", SENSORS, (RECORDER,),
    "REP-145 in the graph's NED/FRD frames: orientation = the body frame's attitude in odom_ned from the gyro compass "
    "(heading) and the MRU (roll; pitch, which the plant does not model, read as 0), the last values held; "
    "angular_velocity x = MRU roll rate, y = pitch rate (0), z = rate-of-turn sensor [rad/s]; covariances diagonal: "
    "each sensor's configured error variance (bias, wander, noise and steps); linear_acceleration not measured "
    "(linear_acceleration_covariance[0] = -1)",
    BODY_FRAME, "every control period (a run with sensors)", PER_STEP,
)
NAV_SAT_FIX = Topic(
    "/sensors/fix", "sensor_msgs/msg/NavSatFix", SENSORS, (RECORDER,),
    "GNSS fix: latitude, longitude [deg, WGS84] of the measured north/east through the run's datum (ship_base.geodesy, "
    "pymap3d); altitude not measured (NaN); position_covariance in ENU [m^2], diagonal known (east, north; up NaN); "
    "status STATUS_FIX, service GPS; header.frame_id the receiver's (the body frame)",
    BODY_FRAME, "at the receiver's rate (1 Hz), when a fix comes (none on a dropout)", PER_STEP,
)
GNSS_VELOCITY = Topic(
    "/sensors/velocity_over_ground", "geometry_msgs/msg/TwistWithCovarianceStamped", SENSORS, (RECORDER,),
    "GNSS course and speed over ground as a velocity: twist.linear x = north, y = east [m/s] (components in odom_ned, "
    "header.frame_id the receiver's, as nmea_navsat_driver's vel); covariance of (x, y) from the course and speed "
    "errors; the components not measured (z, angular) have variance -1",
    BODY_FRAME, "at the receiver's rate (1 Hz), with each fix", PER_STEP,
)
SPEED_LOG = Topic(
    "/sensors/speed_log", "geometry_msgs/msg/TwistWithCovarianceStamped", SENSORS, (RECORDER,),
    "speed log: twist.linear.x = surge u through the water [m/s] in the body frame; its variance from the log's errors; "
    "the components not measured have variance -1",
    BODY_FRAME, "at the log's rate (1 Hz)", PER_STEP,
)

DIAGNOSTICS = Topic(
    "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "every node", (RECORDER, NMEA),
    "alarms: status[i].name = <node>/<alarm> (off_heading, gyro_timeout, command_timeout, rejected_input, "
    "no_valid_gains, controller_lost; in track mode cross_track, course_difference, wheel_over_pre_warning, end_of_track), "
    "level OK/WARN/ERROR, message text, values key/value details",
    "", "when an alarm is raised or cleared, repeated every 10 s of sim time while active; signed (the tag is the last "
    "KeyValue of the last status, key ship_bridge_tag)", Qos(depth=100), signed=True,
)

PARAMETER_EVENTS = Topic(
    "/parameter_events", "rcl_interfaces/msg/ParameterEvent", "every node (rclpy)", (RECORDER,),
    "every run-time parameter change (ros2 param set): node, changed parameters, stamped in wall time (the nodes' "
    "declarations at start are not recorded)",
    "", "on every change", Qos(depth=1000, durability=Durability.VOLATILE),
)

NMEA_ORDER = Topic(
    "/nmea/course_order", "sensor_msgs/msg/JointState", NMEA, (PLANT, RECORDER),
    "a heading order from the NMEA side (an HTC's heading-to-steer), for the console: name = [course], position = "
    "[course ordered, rad, 0..2pi]; header.stamp = sim time of the gateway's latest state when it took the order; "
    "effort = the link's tag. The console makes it the course in force, as a user's setpoint",
    BODY_FRAME, "on every new heading order of an HTC (at most one per order interval)",
    Qos(depth=100, durability=Durability.VOLATILE), signed=True,
)
NMEA_ROUTE = Topic(
    "/nmea/route", "sensor_msgs/msg/JointState", NMEA, (AUTOPILOT, RECORDER),
    "the leg a chart plotter steers (APB's bearing origin to destination through RMB's destination), as a route for "
    "the track mode: name = [wp0_north, wp0_east, wp1_north, wp1_east], position = the waypoints [m] in odom_ned; "
    "header.stamp = sim time of the gateway's latest state; effort = the link's tag",
    BODY_FRAME, "on every new leg", Qos(depth=10, durability=Durability.VOLATILE), signed=True,
)

#: Every topic of the contract, in the order the README lists them.
TOPICS: tuple[Topic, ...] = (
    CLOCK, COURSE_SETPOINT, ROUTE, STATE, ODOMETRY, RUDDER_COMMAND, STABILIZER_COMMAND, COURSE_ORDER, SET_COURSE, WAVE_ELEVATION,
    HEADING_DEG, RUDDER_DEG, ROLL_DEG, COG_DEG, SOG_KN, XTE_M, MEASUREMENTS, IMU, NAV_SAT_FIX, GNSS_VELOCITY, SPEED_LOG,
    DIAGNOSTICS, PARAMETER_EVENTS, NMEA_ORDER, NMEA_ROUTE,
)

#: Joints the plant appends to every vessel's in ``/ship/state``: position [m] in odom_ned and velocity over ground [m/s].
POSITION_JOINTS = ("north", "east")

#: The topics the recorder logs (all but the users' orders, whose one reader is the console: a ``ros2 topic pub --once``
#: then always reaches it; what the console took is on ``/console/course_order``, what it refused on ``/diagnostics``).
RECORDED: tuple[Topic, ...] = (CLOCK,) + tuple(t for t in TOPICS if RECORDER in t.subscribers)  # /clock: written from the states

#: The graph's own links: JointStates that carry the run's tag (:mod:`ship_msgs.auth`), accepted from nobody else.
SIGNED: tuple[Topic, ...] = tuple(t for t in TOPICS if t.signed)

#: Where the log keeps what came on a signed topic without the graph's tag: ``/refused`` + the topic's name, apart
#: from the graph's own channel, at the graph's time (evidence; no forged stamp moves the log's time).
REFUSED_PREFIX = "/refused"


def refused(topic: Topic) -> Topic:
    """The log's evidence channel of a signed ``topic`` (same type; not a topic anyone publishes)."""
    from dataclasses import replace

    return replace(topic, name=REFUSED_PREFIX + topic.name, publisher="nobody (log only)", subscribers=(),
                   units=f"messages on {topic.name} without this run's tag, as received", signed=False)


#: Every channel of a log: the recorded topics, then the evidence channels of the signed ones.
LOG_CHANNELS: tuple[Topic, ...] = RECORDED + tuple(refused(t) for t in SIGNED)

#: In a controller's ``owns``: the vessel's steering actuator (``rudder`` on the ore carrier, ``pod`` on the cruise ship).
STEERING = "<steering>"

#: Largest number of joints a JointState of the contract may carry; longer arrays are refused unread.
MAX_JOINTS = 16
#: Largest serialized JointState accepted [bytes]: MAX_JOINTS names and values, with room to spare.
MAX_JOINT_STATE_BYTES = 4096


@dataclass(frozen=True)
class Controller:
    """A controller of the graph, declared once: bringup starts it, the plant waits for it and takes its commands.

    Its node (the module bringup runs) is the application's to name: :data:`ship_bridge.supervisor.NODE_MODULES`.

    Attributes
    ----------
    role : str
        Role and node name.
    command : Topic
        The topic it commands on (one command per state, stamped with the state's stamp).
    owns : tuple of str
        Actuators it may command (``STEERING`` is the vessel's steering actuator); a command naming
        any other is refused.
    description : str
    """

    role: str
    command: Topic
    owns: tuple[str, ...]
    description: str

    def actuators(self, steering_joint: str, command_names: tuple[str, ...]) -> tuple[str, ...]:
        """The vessel's actuators this controller commands, in the vessel's command order."""
        owned = {steering_joint if a == STEERING else a for a in self.owns}
        return tuple(n for n in command_names if n in owned)


#: The graph's controllers, by role.
CONTROLLERS: dict[str, Controller] = {
    AUTOPILOT: Controller(AUTOPILOT, RUDDER_COMMAND, (STEERING,), "PD heading autopilot (paper 1, eq. 4)"),
    STABILIZER: Controller(STABILIZER, STABILIZER_COMMAND, ("fin", "pod"), "roll stabilizer, LQR / FW-LQR on fins and pods (paper 2)"),
}

def state_readers(controllers, measured: bool) -> frozenset[str]:
    """The roles among ``controllers`` (and the sensors node) that read ``/ship/state``: with instruments (``measured``)
    the readers of :data:`MEASUREMENTS` read the sensors node's instead, and the sensors node reads the state."""
    if not measured:
        return frozenset(controllers)
    return frozenset(c for c in controllers if c not in MEASUREMENTS.subscribers) | {SENSORS}


def by_name(name: str) -> Topic:
    """Look a topic up by name; ``KeyError`` lists the known names."""
    for topic in TOPICS:
        if topic.name == name:
            return topic
    raise KeyError(f"no topic {name!r} in the contract; known: {', '.join(t.name for t in TOPICS)}")
