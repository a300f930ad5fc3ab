"""A ROS 2 peer built on Eclipse Cyclone DDS (its Python binding), not on qftr's DDS.

It publishes `sensor_msgs/msg/LaserScan` and `nav_msgs/msg/Odometry` exactly as a ROS 2 node
does (DDS topics `rt/<name>`, types `<pkg>::msg::dds_::<Type>_`, sensor-data QoS: best
effort, keep last 5) and subscribes to qftr's `geometry_msgs/msg/PoseArray` detections and
`nav_msgs/msg/Odometry` tracks (ROS 2's default QoS: reliable, keep last 10).

usage: python3 cyclone_ros2.py peer DOMAIN SCANS.json OUT.json
       python3 cyclone_ros2.py listen DOMAIN SECONDS OUT.json
SCANS.json: {"scans": [{"stamp", "frame", "angle_min", "angle_max", "angle_increment",
"range_min", "range_max", "ranges", "odom": [x, y, yaw]}], "bad": [same, sent after]}; an
angle may be the string "nan".
OUT.json: {"detections": [{"stamp", "frame", "poses": [[x, y], ...]}], "tracks": [...]}.
`listen` subscribes to `/scan` and `/odom` for SECONDS (as `qftr replay --ros2` publishes
them) and writes {"scans": [{"stamp", "frame", "angle_min", "angle_increment", "range_min",
"range_max", "ranges"}], "odom": [{"stamp", "xy", "yaw"}]}.
"""

import json
import math
import sys
import time
from dataclasses import dataclass


from cyclonedds.core import Qos, Policy
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl import types as t
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: t.int32
    nanosec: t.uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class LaserScan(IdlStruct, typename="sensor_msgs::msg::dds_::LaserScan_"):
    header: Header
    angle_min: t.float32
    angle_max: t.float32
    angle_increment: t.float32
    time_increment: t.float32
    scan_time: t.float32
    range_min: t.float32
    range_max: t.float32
    ranges: t.sequence[t.float32]
    intensities: t.sequence[t.float32]


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: t.float64
    y: t.float64
    z: t.float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: t.float64
    y: t.float64
    z: t.float64
    w: t.float64


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
class PoseArray(IdlStruct, typename="geometry_msgs::msg::dds_::PoseArray_"):
    header: Header
    poses: t.sequence[Pose]


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose
    covariance: t.array[t.float64, 36]


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: t.float64
    y: t.float64
    z: t.float64


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3
    angular: Vector3


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist
    covariance: t.array[t.float64, 36]


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header
    child_frame_id: str
    pose: PoseWithCovariance
    twist: TwistWithCovariance


SENSOR = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5), Policy.Durability.Volatile)
DEFAULT = Qos(
    Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)),
    Policy.History.KeepLast(1000),
    Policy.Durability.Volatile,
)


def valid(samples):
    """The samples that carry data (a writer going away arrives as an `InvalidSample`)."""
    return [m for m in samples if hasattr(m, "header")]


def stamp(s):
    sec = math.floor(s)
    return Time(sec=int(sec), nanosec=min(int(round((s - sec) * 1e9)), 999_999_999))


def seconds_of(tm):
    return tm.sec + tm.nanosec * 1e-9


def scan_msg(s):
    return LaserScan(
        header=Header(stamp=stamp(s["stamp"]), frame_id=s["frame"]),
        angle_min=float(s["angle_min"]),
        angle_max=float(s["angle_max"]),
        angle_increment=float(s["angle_increment"]),
        time_increment=0.0,
        scan_time=0.0,
        range_min=s["range_min"],
        range_max=s["range_max"],
        ranges=s["ranges"],
        intensities=[],
    )


def odom_msg(s):
    x, y, yaw = s["odom"]
    zero = [0.0] * 36
    return Odometry(
        header=Header(stamp=stamp(s["stamp"]), frame_id="odom"),
        child_frame_id="base_link",
        pose=PoseWithCovariance(
            pose=Pose(
                position=Point(x=x, y=y, z=0.0),
                orientation=Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)),
            ),
            covariance=zero,
        ),
        twist=TwistWithCovariance(
            twist=Twist(linear=Vector3(x=0.0, y=0.0, z=0.0), angular=Vector3(x=0.0, y=0.0, z=0.0)),
            covariance=zero,
        ),
    )


def main(domain, scans_path, out_path):
    with open(scans_path) as f:
        data = json.load(f)
    dp = DomainParticipant(domain)
    scan_w = DataWriter(dp, Topic(dp, "rt/scan", LaserScan), qos=SENSOR)
    odom_w = DataWriter(dp, Topic(dp, "rt/odom", Odometry), qos=SENSOR)
    det_r = DataReader(dp, Topic(dp, "rt/qftr/detections", PoseArray), qos=DEFAULT)
    trk_r = DataReader(dp, Topic(dp, "rt/qftr/tracks", Odometry), qos=DEFAULT)
    print("ready", flush=True)
    # Wait until qftr's node has matched both ends (discovery), at most 45 s: RustDDS announces
    # its participant every 10 s, so a lost first announcement costs 10 s, two cost 20.
    deadline = time.time() + 45
    while time.time() < deadline:
        if (
            scan_w.get_matched_subscriptions()
            and odom_w.get_matched_subscriptions()
            and det_r.get_matched_publications()
            and trk_r.get_matched_publications()
        ):
            break
        time.sleep(0.05)
    else:
        print("qftr's node was not discovered", file=sys.stderr)
        sys.exit(3)
    time.sleep(0.5)
    detections, tracks = [], []

    def drain():
        for m in valid(det_r.take(N=1000)):
            detections.append(
                {
                    "stamp": seconds_of(m.header.stamp),
                    "frame": m.header.frame_id,
                    "poses": [[p.position.x, p.position.y] for p in m.poses],
                }
            )
        for m in valid(trk_r.take(N=1000)):
            p = m.pose.pose
            tracks.append(
                {
                    "stamp": seconds_of(m.header.stamp),
                    "frame": m.header.frame_id,
                    "id": m.child_frame_id,
                    "xy": [p.position.x, p.position.y],
                    "speed": m.twist.twist.linear.x,
                }
            )

    for s in data["scans"] + data["bad"]:
        odom_w.write(odom_msg(s))
        time.sleep(0.005)
        scan_w.write(scan_msg(s))
        time.sleep(0.02)
        drain()
    end = time.time() + 3
    while time.time() < end:
        drain()
        time.sleep(0.05)
    with open(out_path, "w") as f:
        json.dump({"detections": detections, "tracks": tracks}, f)


def listen(domain, seconds, out_path):
    dp = DomainParticipant(domain)
    scan_r = DataReader(dp, Topic(dp, "rt/scan", LaserScan), qos=SENSOR)
    odom_r = DataReader(dp, Topic(dp, "rt/odom", Odometry), qos=SENSOR)
    # Ready: the publisher may start now (it then finds this participant at once).
    print("ready", flush=True)
    scans, odom = [], []
    end = time.time() + seconds
    last = None
    # Until SECONDS have passed, or 3 s after the last scan once one came.
    while time.time() < end and (last is None or time.time() - last < 3):
        got = valid(scan_r.take(N=1000))
        if got:
            last = time.time()
        for m in got:
            scans.append(
                {
                    "stamp": seconds_of(m.header.stamp),
                    "frame": m.header.frame_id,
                    "angle_min": m.angle_min,
                    "angle_increment": m.angle_increment,
                    "range_min": m.range_min,
                    "range_max": m.range_max,
                    "ranges": list(m.ranges),
                }
            )
        for m in valid(odom_r.take(N=1000)):
            p = m.pose.pose
            q = p.orientation
            yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
            odom.append({"stamp": seconds_of(m.header.stamp), "xy": [p.position.x, p.position.y], "yaw": yaw})
        time.sleep(0.01)
    with open(out_path, "w") as f:
        json.dump({"scans": scans, "odom": odom}, f)


if __name__ == "__main__":
    if sys.argv[1] == "peer":
        main(int(sys.argv[2]), sys.argv[3], sys.argv[4])
    else:
        listen(int(sys.argv[2]), float(sys.argv[3]), sys.argv[4])
