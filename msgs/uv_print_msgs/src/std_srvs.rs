//! `std_srvs`: Trigger (the bridge's `~/stop`).

ros_msg! {
    /// `std_srvs/Trigger_Request`: no fields. rosidl gives every empty structure one
    /// placeholder octet on the wire, so this one has it too (the `.srv` check skips it).
    #[derive(Default)]
    "std_srvs/Trigger_Request" struct TriggerRequest {
        structure_needs_at_least_one_member: u8,
    }
}

ros_msg! {
    /// `std_srvs/Trigger_Response`.
    #[derive(Default)]
    "std_srvs/Trigger_Response" struct TriggerResponse {
        success: bool,
        message: String,
    }
}

ros_srv! {
    /// `std_srvs/srv/Trigger`.
    "std_srvs" / "Trigger": Trigger { TriggerRequest, TriggerResponse }
}
