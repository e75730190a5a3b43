"""ROS bags: ROS1 ``.bag`` files and ROS2 bag folders (``metadata.yaml`` with ``.db3`` or ``.mcap`` storage), read
with ``rosbags.highlevel.AnyReader`` (``pip install rosbags``; imported only when a bag is read).

Topics (settings): ``image_topic`` (``sensor_msgs/Image`` or ``sensor_msgs/CompressedImage``), ``imu_topic``
(``sensor_msgs/Imu``), ``ground_truth_topic`` (optional: ``geometry_msgs/PoseStamped``,
``geometry_msgs/PoseWithCovarianceStamped``, ``geometry_msgs/TransformStamped`` or ``nav_msgs/Odometry``; the pose
is taken as the IMU's, as UZH-FPV's ``/groundtruth/pose`` is). The defaults are UZH-FPV's bag topics. A bag
carries no camera model: ``calibration`` (a Kalibr camchain with ``T_cam_imu``) is required.

Sensor time is every message's ``header.stamp`` (``sec + 1e-9 * nanosec``), never the bag's log time (when the
recorder received it). Conversions, once, here, as the UZH-FPV reader does: the IMU's front-left-up axes -> front-
right-down (``imu_frame_convention=flu``; ``frd`` / ``sensor`` keep them); the z-up world -> z down (``world=zup``;
``ned`` keeps it); ROS's w-last quaternions -> w-first; camera times -> the IMU clock
(``t_imu = t_cam + timeshift_cam_imu``). Ground truth velocity is differentiated from positions, smoothed.

Frames are not held in memory: the image messages are indexed once (header stamp, log time and the message's rank
among those of the same log time) and each frame is read back by its log-time window
(``reader.messages(connections, start, stop)``); frames read in order continue one open message stream, so a pass
over a flight reads the bag once. IMU and ground truth are read when first used.
"""

from __future__ import annotations

import os
import threading
import weakref
from pathlib import Path

import cv2
import numpy as np

from posenet_lab.geometry.frames import FLU_R_FRD, pose_zup_to_ned, quaternion_to_rotation, quaternion_xyzw_to_wxyz

from ..sequence import Frames, GroundTruth, ImuSamples, Sequence, SequenceError
from . import SEQUENCE_FORMATS
from .calibration import kalibr_camera
from .common import check_resolution, to_grey, velocity_from_positions, with_resolution_check

FRD_TO_FLU = np.eye(4)
FRD_TO_FLU[:3, :3] = FLU_R_FRD

IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
IMU_TYPES = ("sensor_msgs/msg/Imu",)
POSE_TYPES = ("geometry_msgs/msg/PoseStamped", "geometry_msgs/msg/PoseWithCovarianceStamped",
              "geometry_msgs/msg/TransformStamped", "nav_msgs/msg/Odometry")
IMU_FRAME_CONVENTIONS = {"flu": "frd", "frd": "frd", "sensor": "sensor"}  # setting -> the Sequence's imu_frame
WORLDS = ("zup", "ned")
STORAGE_SUFFIXES = (".db3", ".mcap")

# Raw image encodings: channels, bytes per channel, conversion of the channels to grey.
ENCODINGS = {
    "mono8": (1, 1, None), "8uc1": (1, 1, None), "mono16": (1, 2, None), "16uc1": (1, 2, None),
    "bgr8": (3, 1, cv2.COLOR_BGR2GRAY), "rgb8": (3, 1, cv2.COLOR_RGB2GRAY), "8uc3": (3, 1, cv2.COLOR_BGR2GRAY),
    "bgra8": (4, 1, cv2.COLOR_BGRA2GRAY), "rgba8": (4, 1, cv2.COLOR_RGBA2GRAY), "8uc4": (4, 1, cv2.COLOR_BGRA2GRAY),
}


def rosbags_available() -> bool:
    from importlib.util import find_spec

    return find_spec("rosbags") is not None


# ---------------------------------------------------------------------------------------------------------------
# Bags


def bag_path(root: Path) -> Path:
    """What ``AnyReader`` opens: a ``.bag`` file, or a ROS2 bag's folder (also when given its ``metadata.yaml`` or
    one of its storage files)."""
    root = Path(root)
    if root.is_file() and (root.name == "metadata.yaml" or root.suffix in STORAGE_SUFFIXES) \
            and (root.parent / "metadata.yaml").is_file():
        return root.parent
    return root


def open_bag(path: Path):
    """An open ``AnyReader`` on ``path``; an unreadable bag is a :class:`SequenceError` naming it."""
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise SequenceError(f"{path}: reading ROS bags needs the rosbags package (pip install rosbags)") from None
    try:
        # The default typestore only serves ROS2 bags recorded without message definitions (before Iron);
        # ROS1 bags always carry theirs.
        reader = AnyReader([Path(path)], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except Exception as error:  # AnyReaderError, the storage readers' errors, a truncated file
        raise SequenceError(f"{path}: not a readable ROS bag ({type(error).__name__}: {error})") from None
    return reader


def _close(reader) -> None:
    try:
        reader.close()
    except Exception:  # already closed, or half-open after an error
        pass


# Readers and message streams a forked process inherited: kept referenced there, never closed or collected (that
# would run the storage's clean-up, e.g. SQLite's, on the parent's handles from the child).
INHERITED: list = []


class BagFile:
    """One bag opened once per process (a forked data-loader worker opens its own) and closed when collected.

    ``lock`` serialises the use of the reader between threads."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.lock = threading.RLock()
        self._reader = None
        self._pid: int | None = None
        self._finalizer: weakref.finalize | None = None

    @property
    def reader(self):
        if self._reader is None or self._pid != os.getpid():
            if self._finalizer is not None and self._pid != os.getpid():
                self._finalizer.detach()  # another process's handle: leave it to that process
                INHERITED.append(self._reader)
            self._reader = open_bag(self.path)
            self._pid = os.getpid()
            self._finalizer = weakref.finalize(self, _close, self._reader)
        return self._reader

    def close(self) -> None:
        if self._finalizer is not None:
            self._finalizer()
        self._reader, self._pid, self._finalizer = None, None, None


def topic_connections(reader, bag: Path, topic: str, setting: str, types: tuple[str, ...],
                      required: bool = True) -> list:
    """The connections of ``topic``; a missing topic (when ``required``) or one of another message type is an
    error that names the bag and the setting and lists the bag's topics."""
    connections = [c for c in reader.connections if c.topic == topic]
    if not connections and not topic.startswith("/"):
        connections = [c for c in reader.connections if c.topic == "/" + topic]
    if not connections:
        if not required:
            return []
        listing = ", ".join(f"{name} ({info.msgtype}, {info.msgcount} messages)"
                            for name, info in sorted(reader.topics.items())) or "none"
        raise SequenceError(f"{bag}: no topic {topic!r} ({setting}); the bag's topics: {listing}")
    wrong = sorted({c.msgtype for c in connections} - set(types))
    if wrong:
        raise SequenceError(f"{bag}: topic {topic!r} ({setting}) carries {wrong[0]} messages; expected one of "
                            f"{list(types)}")
    return connections


def bag_messages(reader, bag: Path, topic: str, connections: list, start: int | None = None,
                 stop: int | None = None):
    """``(connection, log time ns, message)`` of ``connections``; a corrupt bag names the bag and the topic."""
    try:
        for connection, log_ns, raw in reader.messages(connections=connections, start=start, stop=stop):
            yield connection, log_ns, reader.deserialize(raw, connection.msgtype)
    except SequenceError:
        raise
    except Exception as error:  # the storage readers' errors, deserialisation errors
        raise SequenceError(f"{bag}: topic {topic!r} cannot be read ({type(error).__name__}: {error})") from None


def header_stamp(message, where: str) -> tuple[int, int]:
    """``(sec, nanosec)`` of ``message.header.stamp`` (ROS1's ``secs``/``nsecs`` are read by rosbags as ROS2's)."""
    try:
        stamp = message.header.stamp
        return int(stamp.sec), int(stamp.nanosec)
    except AttributeError:
        raise SequenceError(f"{where}: the message has no header stamp") from None


def stamps_to_seconds(stamps: list[tuple[int, int]]) -> tuple[np.ndarray, np.ndarray]:
    """Seconds (``sec + 1e-9 * nanosec``, float64) and exact nanoseconds (int64) of header stamps."""
    values = np.array(stamps, dtype=np.int64).reshape(-1, 2)
    return values[:, 0] + 1e-9 * values[:, 1], values[:, 0] * 1_000_000_000 + values[:, 1]


def check_stamps_increasing(t: np.ndarray, ns: np.ndarray, bag: Path, topic: str, what: str) -> None:
    """Header stamps must increase strictly; the error names the bag, the topic and the first message that does
    not (its index in the topic, from 0)."""
    bad = np.flatnonzero(np.diff(ns) <= 0)
    if len(bad):
        i = int(bad[0]) + 1
        hint = " (a zero stamp: the publisher did not fill header.stamp)" if ns[i] == 0 else ""
        raise SequenceError(f"{bag} {topic} message {i}: {what} header stamp {float(t[i])!r} does not come after the "
                            f"previous one ({float(t[i - 1])!r} at message {i - 1}): timestamps out of order or "
                            f"repeated{hint}")


def check_stamp_gaps(t: np.ndarray, bag: Path, topic: str, max_gap_s: float, setting: str) -> None:
    gaps = np.diff(t)
    if len(gaps) and gaps.max() > max_gap_s:
        i = int(np.argmax(gaps > max_gap_s)) + 1
        raise SequenceError(f"{bag} {topic} message {i}: a gap of {gaps[i - 1]:.4f} s in the IMU samples (after "
                            f"message {i - 1}) is longer than {setting}={max_gap_s} s")


# ---------------------------------------------------------------------------------------------------------------
# Images


def decode_image(message, msgtype: str, where: str) -> np.ndarray:
    """``(H, W) uint8`` grey image of a ``sensor_msgs/Image`` (rows ``step`` bytes long, padding dropped) or a
    ``sensor_msgs/CompressedImage`` (PNG, JPEG, ... decoded by OpenCV)."""
    data = np.asarray(message.data, dtype=np.uint8).reshape(-1)
    if msgtype == "sensor_msgs/msg/CompressedImage":
        image = cv2.imdecode(data, cv2.IMREAD_UNCHANGED) if len(data) else None
        if image is None:
            raise SequenceError(f"{where}: compressed image ({message.format!r}, {len(data)} bytes) cannot be "
                                "decoded")
        return to_grey(image)
    encoding = str(message.encoding).lower()
    if encoding not in ENCODINGS:
        raise SequenceError(f"{where}: image encoding {message.encoding!r} is not supported; expected one of "
                            f"{sorted(ENCODINGS)}")
    channels, size, conversion = ENCODINGS[encoding]
    height, width, step = int(message.height), int(message.width), int(message.step)
    row = width * channels * size
    if height < 1 or width < 1 or step < row or len(data) < height * step:
        raise SequenceError(f"{where}: image {width}x{height} {encoding} with step {step} does not fit its "
                            f"{len(data)} bytes of data")
    rows = data[: height * step].reshape(height, step)[:, :row]
    if size == 2:
        dtype = np.dtype(">u2" if message.is_bigendian else "<u2")
        image = np.ascontiguousarray(rows).view(dtype).reshape(height, width, channels).astype(np.uint16)
    else:
        image = rows.reshape(height, width, channels)
    image = image[:, :, 0] if channels == 1 else cv2.cvtColor(np.ascontiguousarray(image), conversion)
    return to_grey(image).copy()  # a writable array of its own, not a view into the bag's buffer


class BagImages:
    """``index -> (H, W) uint8`` image of an indexed image topic, read back from the bag.

    Each frame is found again by its log time (``start=log_ns``) and its rank among the topic's messages of that log
    time. The stream opened for a frame runs to the log time of the ``STREAM_FRAMES``-th frame after it (``stop``,
    which bounds what an MCAP reader sets up), and a frame right after the one last read continues it instead of
    opening a new one. The message found must carry the indexed header stamp (the bag changed otherwise)."""

    STREAM_FRAMES = 64

    def __init__(self, bag: BagFile, topic: str, setting: str, log_ns: np.ndarray, rank: np.ndarray,
                 stamp_ns: np.ndarray, names: list[str]) -> None:
        self.bag, self.topic, self.setting = bag, topic, setting
        self.log_ns, self.rank, self.stamp_ns, self.names = log_ns, rank, stamp_ns, names
        self._stream = None
        self._next: int | None = None
        self._last = -1  # the last frame the open stream reaches

    def _open_stream(self, index: int):
        reader = self.bag.reader
        connections = topic_connections(reader, self.bag.path, self.topic, self.setting, IMAGE_TYPES)
        stop = int(self.log_ns[min(index + self.STREAM_FRAMES, len(self.log_ns)) - 1]) + 1
        self._last = int(np.searchsorted(self.log_ns, stop, side="left")) - 1  # and the frames of the same log time
        stream = bag_messages(reader, self.bag.path, self.topic, connections, start=int(self.log_ns[index]), stop=stop)
        for _ in range(int(self.rank[index])):
            next(stream, None)
        return stream

    def __call__(self, index: int) -> np.ndarray:
        with self.bag.lock:
            if self._stream is not None and self.bag._pid != os.getpid():
                INHERITED.append(self._stream)  # the parent's stream, in a forked worker
                self._stream = None
            if self._stream is None or index != self._next or index > self._last:
                self.close()
                self._stream = self._open_stream(index)
            try:
                item = next(self._stream, None)
            except SequenceError:
                self.close()
                raise
            if item is None:
                self.close()
                raise SequenceError(f"{self.names[index]}: the message is no longer in the bag (was it changed "
                                    "after the sequence was opened?)")
            connection, _, message = item
            sec, nanosec = header_stamp(message, self.names[index])
            if sec * 1_000_000_000 + nanosec != self.stamp_ns[index]:
                self.close()
                raise SequenceError(f"{self.names[index]}: the message read back has header stamp "
                                    f"{sec + 1e-9 * nanosec!r}, not the indexed one (was the bag changed after the "
                                    "sequence was opened?)")
            self._next = index + 1
            return decode_image(message, connection.msgtype, self.names[index])

    def close(self) -> None:
        if self._stream is not None:
            self._stream.close()
        self._stream, self._next, self._last = None, None, -1


# ---------------------------------------------------------------------------------------------------------------
# The reader


def pose_fields(message, msgtype: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Position ``(x, y, z)`` and w-last quaternion ``(x, y, z, w)`` of a pose message."""
    if msgtype == "geometry_msgs/msg/TransformStamped":
        p, q = message.transform.translation, message.transform.rotation
    else:
        pose = message.pose if msgtype == "geometry_msgs/msg/PoseStamped" else message.pose.pose
        p, q = pose.position, pose.orientation
    return (p.x, p.y, p.z), (q.x, q.y, q.z, q.w)


@SEQUENCE_FORMATS.register("rosbag", available=rosbags_available,
                           absent_reason="reading ROS bags needs the rosbags package (pip install rosbags)")
class RosbagReader:
    """Settings: ``image_topic``, ``imu_topic``, ``ground_truth_topic`` (optional; ``None`` or ``""``: none),
    ``calibration`` (Kalibr camchain path, required), ``camera`` (its entry, ``cam0``), ``imu_frame_convention``
    (``flu``: convert to front-right-down; ``frd`` / ``sensor``: keep the IMU's axes), ``world`` (``zup``: convert
    to z down; ``ned``: already z down), ``max_imu_gap_s``, ``floor_z`` (the floor's height in the bag's world,
    metres), ``velocity_window_s``."""

    @staticmethod
    def detect(root: Path) -> bool:
        root = Path(root)
        if root.suffix == ".bag":
            return root.is_file()
        path = bag_path(root)
        return path.is_dir() and (path / "metadata.yaml").is_file()

    def __init__(self, image_topic: str = "/snappy_cam/stereo_l", imu_topic: str = "/snappy_imu",
                 ground_truth_topic: str | None = "/groundtruth/pose", calibration: str | None = None,
                 camera: str = "cam0", imu_frame_convention: str = "flu", world: str = "zup",
                 max_imu_gap_s: float = 0.05, floor_z: float = 0.0, velocity_window_s: float = 0.05) -> None:
        if imu_frame_convention not in IMU_FRAME_CONVENTIONS:
            raise SequenceError(f"sequence_settings.imu_frame_convention={imu_frame_convention!r} is unknown; "
                                "expected one of "
                                f"{list(IMU_FRAME_CONVENTIONS)}")
        if world not in WORLDS:
            raise SequenceError(f"sequence_settings.world={world!r} is unknown; expected one of {list(WORLDS)}")
        self.image_topic, self.imu_topic = str(image_topic), str(imu_topic)
        self.ground_truth_topic = str(ground_truth_topic) if ground_truth_topic else None
        self.calibration, self.camera = calibration, camera
        self.imu_frame_convention, self.world = imu_frame_convention, world
        self.max_imu_gap_s, self.floor_z, self.velocity_window_s = float(max_imu_gap_s), float(floor_z), \
            float(velocity_window_s)

    @property
    def flu(self) -> bool:
        return self.imu_frame_convention == "flu"

    def read(self, root: Path) -> Sequence:
        root = Path(root)
        path = bag_path(root)
        if not path.exists():
            raise SequenceError(f"ROS bag {str(path)!r} does not exist")
        if not self.calibration:
            raise SequenceError(f"{path}: a ROS bag carries no camera model; set sequence_settings.calibration=PATH "
                                "(a Kalibr "
                                "camchain yaml with T_cam_imu and timeshift_cam_imu)")
        calibration = Path(self.calibration)
        camera, cam_T_imu_sensor, shift = kalibr_camera(calibration, self.camera)

        bag = BagFile(path)
        with bag.lock:
            reader = bag.reader
            topic_connections(reader, path, self.imu_topic, "sequence_settings.imu_topic", IMU_TYPES)
            has_truth = bool(self.ground_truth_topic) and bool(topic_connections(
                reader, path, self.ground_truth_topic, "sequence_settings.ground_truth_topic", POSE_TYPES,
                required=False))
            load, t_cam, names = self.index_images(bag)
        check_resolution(load, camera, calibration)

        return Sequence(
            name=path.stem if path.is_file() else path.name, source=path, format="rosbag",
            frames=Frames(t_cam + shift, with_resolution_check(load, camera, calibration, names), names),
            camera=camera, cam_T_imu=cam_T_imu_sensor @ FRD_TO_FLU if self.flu else cam_T_imu_sensor,
            timeshift_cam_imu=shift,
            imu_frame=IMU_FRAME_CONVENTIONS[self.imu_frame_convention],
            floor_z=-self.floor_z if self.world == "zup" else self.floor_z,
            load_imu=lambda: self.read_imu(path),
            load_ground_truth=(lambda: self.read_ground_truth(path)) if has_truth else None,
        )

    def index_images(self, bag: BagFile) -> tuple[BagImages, np.ndarray, list[str]]:
        """One pass over the image topic: header stamps, log times and ranks (no image is kept)."""
        topic, setting = self.image_topic, "sequence_settings.image_topic"
        connections = topic_connections(bag.reader, bag.path, topic, setting, IMAGE_TYPES)
        topic = connections[0].topic
        stamps, log_times, ranks = [], [], []
        for i, (_, log_ns, message) in enumerate(bag_messages(bag.reader, bag.path, topic, connections)):
            stamps.append(header_stamp(message, f"{bag.path} {topic} message {i}"))
            ranks.append(ranks[-1] + 1 if log_times and log_times[-1] == log_ns else 0)
            log_times.append(log_ns)
        if not stamps:
            raise SequenceError(f"{bag.path}: topic {topic!r} ({setting}) holds no messages")
        t_cam, stamp_ns = stamps_to_seconds(stamps)
        check_stamps_increasing(t_cam, stamp_ns, bag.path, topic, "image")
        names = [f"{bag.path} {topic} message {i}" for i in range(len(stamps))]
        load = BagImages(bag, topic, setting, np.array(log_times, dtype=np.int64), np.array(ranks, dtype=np.int64),
                         stamp_ns, names)
        return load, t_cam, names

    def read_topic(self, path: Path, topic: str, setting: str, types: tuple[str, ...], fields, what: str):
        """Header stamps (seconds, checked increasing) and ``fields(message, msgtype)`` of every message."""
        reader = open_bag(path)
        try:
            connections = topic_connections(reader, path, topic, setting, types)
            topic = connections[0].topic
            stamps, values = [], []
            for i, (connection, _, message) in enumerate(bag_messages(reader, path, topic, connections)):
                stamps.append(header_stamp(message, f"{path} {topic} message {i}"))
                values.append(fields(message, connection.msgtype))
        finally:
            _close(reader)
        if len(stamps) < 2:
            raise SequenceError(f"{path}: topic {topic!r} ({setting}) holds {len(stamps)} messages; at least 2 needed")
        t, ns = stamps_to_seconds(stamps)
        check_stamps_increasing(t, ns, path, topic, what)
        return topic, t, values

    def read_imu(self, path: Path) -> ImuSamples:
        def fields(message, _):
            w, a = message.angular_velocity, message.linear_acceleration
            return (w.x, w.y, w.z, a.x, a.y, a.z)

        topic, t, values = self.read_topic(path, self.imu_topic, "sequence_settings.imu_topic", IMU_TYPES, fields,
                                           "IMU")
        check_stamp_gaps(t, path, topic, self.max_imu_gap_s, "sequence_settings.max_imu_gap_s")
        values = np.array(values, dtype=np.float64)
        gyro, accel = values[:, 0:3], values[:, 3:6]
        if self.flu:
            frd_R_flu = FLU_R_FRD.T
            gyro, accel = gyro @ frd_R_flu.T, accel @ frd_R_flu.T
        return ImuSamples(t, gyro, accel)

    def read_ground_truth(self, path: Path) -> GroundTruth:
        topic, t, values = self.read_topic(path, self.ground_truth_topic, "sequence_settings.ground_truth_topic",
                                           POSE_TYPES,
                                           pose_fields, "ground-truth")
        position = np.array([p for p, _ in values], dtype=np.float64)
        q_xyzw = np.array([q for _, q in values], dtype=np.float64)
        norms = np.linalg.norm(q_xyzw, axis=1)
        if (norms < 1e-9).any():
            i = int(np.argmax(norms < 1e-9))
            raise SequenceError(f"{path} {topic} message {i}: the orientation quaternion has zero length")
        world_R_imu = quaternion_to_rotation(quaternion_xyzw_to_wxyz(q_xyzw))  # ROS: x, y, z, w
        body = FLU_R_FRD if self.flu else None
        if self.world == "zup":
            position, world_R_imu = pose_zup_to_ned(position, world_R_imu, body)
        elif body is not None:
            world_R_imu = world_R_imu @ body
        return GroundTruth(t, position, world_R_imu, velocity_from_positions(t, position, self.velocity_window_s))
