"""IDL types of the cell's ROS 2 messages for Eclipse Cyclone DDS (PyPI `cyclonedds`),
named as rmw_cyclonedds names them (`pkg::msg::dds_::Type_`), field for field as the
.msg files. Service halves carry rmw_cyclonedds' request header first (client guid as
uint64, sequence number as int64), exactly as rmw_cyclonedds_cpp puts them on the wire.
"""
from dataclasses import dataclass, field

from cyclonedds.idl import IdlStruct
from cyclonedds.idl import types as t


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: t.int32 = 0
    nanosec: t.uint32 = 0


@dataclass
class Duration(IdlStruct, typename="builtin_interfaces::msg::dds_::Duration_"):
    sec: t.int32 = 0
    nanosec: t.uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: t.float64 = 0.0
    y: t.float64 = 0.0
    z: t.float64 = 0.0
    w: t.float64 = 1.0


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header = field(default_factory=Header)
    pose: Pose = field(default_factory=Pose)


@dataclass
class Path(IdlStruct, typename="nav_msgs::msg::dds_::Path_"):
    header: Header = field(default_factory=Header)
    poses: t.sequence[PoseStamped] = field(default_factory=list)


@dataclass
class JointTrajectoryPoint(IdlStruct, typename="trajectory_msgs::msg::dds_::JointTrajectoryPoint_"):
    positions: t.sequence[t.float64] = field(default_factory=list)
    velocities: t.sequence[t.float64] = field(default_factory=list)
    accelerations: t.sequence[t.float64] = field(default_factory=list)
    effort: t.sequence[t.float64] = field(default_factory=list)
    time_from_start: Duration = field(default_factory=Duration)


@dataclass
class JointTrajectory(IdlStruct, typename="trajectory_msgs::msg::dds_::JointTrajectory_"):
    header: Header = field(default_factory=Header)
    joint_names: t.sequence[str] = field(default_factory=list)
    points: t.sequence[JointTrajectoryPoint] = field(default_factory=list)


@dataclass
class JointState(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    header: Header = field(default_factory=Header)
    name: t.sequence[str] = field(default_factory=list)
    position: t.sequence[t.float64] = field(default_factory=list)
    velocity: t.sequence[t.float64] = field(default_factory=list)
    effort: t.sequence[t.float64] = field(default_factory=list)


@dataclass
class PrintFlags(IdlStruct, typename="uv_print_msgs::msg::dds_::PrintFlags_"):
    header: Header = field(default_factory=Header)
    source_file: str = ""
    print: t.sequence[bool] = field(default_factory=list)
    source_line: t.sequence[t.uint32] = field(default_factory=list)


@dataclass
class PathMetrics(IdlStruct, typename="uv_print_msgs::msg::dds_::PathMetrics_"):
    header: Header = field(default_factory=Header)
    method: str = ""
    max_position_error_mm: t.float64 = 0.0
    rms_position_error_mm: t.float64 = 0.0
    max_path_deviation_mm: t.float64 = 0.0
    mean_path_deviation_mm: t.float64 = 0.0
    mse_mm2: t.array[t.float64, 3] = field(default_factory=lambda: [0.0] * 3)
    max_error_mm: t.array[t.float64, 3] = field(default_factory=lambda: [0.0] * 3)
    max_orientation_error_deg: t.float64 = 0.0
    mean_orientation_error_deg: t.float64 = 0.0
    max_orientation_error_eq12_deg: t.float64 = 0.0
    completion: t.float64 = 0.0
    ac_mean: t.float64 = 0.0
    ac_max: t.float64 = 0.0
    joint_smoothness: t.float64 = 0.0
    joint_velocity_std: t.array[t.float64, 6] = field(default_factory=lambda: [0.0] * 6)
    joint_velocity_change_std: t.array[t.float64, 6] = field(default_factory=lambda: [0.0] * 6)
    cartesian_velocity_variation_std: t.array[t.float64, 3] = field(default_factory=lambda: [0.0] * 3)
    tcp_speed_cv: t.float64 = 0.0
    tcp_print_speed_mean_mm_s: t.float64 = 0.0
    joint_limit_violations: t.uint32 = 0
    max_joint_speed_ratio: t.float64 = 0.0
    max_joint_accel_ratio: t.float64 = 0.0
    joint_speed_ratio: t.array[t.float64, 6] = field(default_factory=lambda: [0.0] * 6)
    joint_accel_ratio: t.array[t.float64, 6] = field(default_factory=lambda: [0.0] * 6)
    path_length_mm: t.float64 = 0.0
    reference_length_mm: t.float64 = 0.0
    duration_s: t.float64 = 0.0
    trajectory_samples: t.uint32 = 0
    reference_points: t.uint32 = 0
    compared_points: t.uint32 = 0
    max_print_position_error_mm: t.float64 = 0.0


# ---- services, with rmw_cyclonedds' request header (guid, seq) in front ----

@dataclass
class PlanPathRequest(IdlStruct, typename="uv_print_msgs::srv::dds_::PlanPath_Request_"):
    client_guid: t.uint64 = 0
    sequence_number: t.int64 = 0
    method: str = ""
    reference: Path = field(default_factory=Path)
    print: t.sequence[bool] = field(default_factory=list)


@dataclass
class PlanPathResponse(IdlStruct, typename="uv_print_msgs::srv::dds_::PlanPath_Response_"):
    client_guid: t.uint64 = 0
    sequence_number: t.int64 = 0
    success: bool = False
    message: str = ""
    trajectory: JointTrajectory = field(default_factory=JointTrajectory)


@dataclass
class ImportCncRequest(IdlStruct, typename="uv_print_msgs::srv::dds_::ImportCnc_Request_"):
    client_guid: t.uint64 = 0
    sequence_number: t.int64 = 0
    file: str = ""
    format: str = ""


@dataclass
class ImportCncResponse(IdlStruct, typename="uv_print_msgs::srv::dds_::ImportCnc_Response_"):
    client_guid: t.uint64 = 0
    sequence_number: t.int64 = 0
    success: bool = False
    message: str = ""
    points: t.uint32 = 0
    path_length_m: t.float64 = 0.0


@dataclass
class EvaluatePathRequest(IdlStruct, typename="uv_print_msgs::srv::dds_::EvaluatePath_Request_"):
    client_guid: t.uint64 = 0
    sequence_number: t.int64 = 0
    trajectory: JointTrajectory = field(default_factory=JointTrajectory)
    reference: Path = field(default_factory=Path)
    print: t.sequence[bool] = field(default_factory=list)


@dataclass
class EvaluatePathResponse(IdlStruct, typename="uv_print_msgs::srv::dds_::EvaluatePath_Response_"):
    client_guid: t.uint64 = 0
    sequence_number: t.int64 = 0
    success: bool = False
    message: str = ""
    metrics: PathMetrics = field(default_factory=PathMetrics)


# ---- the bridge's /diagnostics and ~/stop (kuka_bridge) ----

@dataclass
class KeyValue(IdlStruct, typename="diagnostic_msgs::msg::dds_::KeyValue_"):
    key: str = ""
    value: str = ""


@dataclass
class DiagnosticStatus(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticStatus_"):
    level: t.byte = 0  # OK 0, WARN 1, ERROR 2, STALE 3 (`byte` in the .msg: an octet)
    name: str = ""
    message: str = ""
    hardware_id: str = ""
    values: t.sequence[KeyValue] = field(default_factory=list)


@dataclass
class DiagnosticArray(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticArray_"):
    header: Header = field(default_factory=Header)
    status: t.sequence[DiagnosticStatus] = field(default_factory=list)


@dataclass
class TriggerRequest(IdlStruct, typename="std_srvs::srv::dds_::Trigger_Request_"):
    client_guid: t.uint64 = 0
    sequence_number: t.int64 = 0
    # rosidl gives the empty request one placeholder octet
    structure_needs_at_least_one_member: t.uint8 = 0


@dataclass
class TriggerResponse(IdlStruct, typename="std_srvs::srv::dds_::Trigger_Response_"):
    client_guid: t.uint64 = 0
    sequence_number: t.int64 = 0
    success: bool = False
    message: str = ""


# rcl_interfaces, for `ros2 param` as an rmw_cyclonedds_cpp client calls it

@dataclass
class ParameterValue(IdlStruct, typename="rcl_interfaces::msg::dds_::ParameterValue_"):
    type: t.uint8 = 0
    bool_value: bool = False
    integer_value: t.int64 = 0
    double_value: t.float64 = 0.0
    string_value: str = ""
    byte_array_value: t.sequence[t.uint8] = field(default_factory=list)
    bool_array_value: t.sequence[bool] = field(default_factory=list)
    integer_array_value: t.sequence[t.int64] = field(default_factory=list)
    double_array_value: t.sequence[t.float64] = field(default_factory=list)
    string_array_value: t.sequence[str] = field(default_factory=list)


@dataclass
class Parameter(IdlStruct, typename="rcl_interfaces::msg::dds_::Parameter_"):
    name: str = ""
    value: ParameterValue = field(default_factory=ParameterValue)


@dataclass
class SetParametersResult(IdlStruct, typename="rcl_interfaces::msg::dds_::SetParametersResult_"):
    successful: bool = False
    reason: str = ""


@dataclass
class ListParametersResult(IdlStruct, typename="rcl_interfaces::msg::dds_::ListParametersResult_"):
    names: t.sequence[str] = field(default_factory=list)
    prefixes: t.sequence[str] = field(default_factory=list)


@dataclass
class ListParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::ListParameters_Request_"):
    client_guid: t.uint64 = 0
    sequence_number: t.int64 = 0
    prefixes: t.sequence[str] = field(default_factory=list)
    depth: t.uint64 = 0


@dataclass
class ListParametersResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::ListParameters_Response_"):
    client_guid: t.uint64 = 0
    sequence_number: t.int64 = 0
    result: ListParametersResult = field(default_factory=ListParametersResult)


@dataclass
class GetParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Request_"):
    client_guid: t.uint64 = 0
    sequence_number: t.int64 = 0
    names: t.sequence[str] = field(default_factory=list)


@dataclass
class GetParametersResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Response_"):
    client_guid: t.uint64 = 0
    sequence_number: t.int64 = 0
    values: t.sequence[ParameterValue] = field(default_factory=list)


@dataclass
class SetParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Request_"):
    client_guid: t.uint64 = 0
    sequence_number: t.int64 = 0
    parameters: t.sequence[Parameter] = field(default_factory=list)


@dataclass
class SetParametersResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Response_"):
    client_guid: t.uint64 = 0
    sequence_number: t.int64 = 0
    results: t.sequence[SetParametersResult] = field(default_factory=list)
