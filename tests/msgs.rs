//! The Rust message types against `msg/*.msg`, field for field and type for type, so the two
//! cannot drift apart. The Rust side is read by tracing the serde structs, not from a list.

use serde_reflection::{ContainerFormat, Format, Registry, Samples, Tracer, TracerConfig};
use wakesteer::io::msgs::{self, Decision, TurbineStates, WindCondition, YawSetpoints};

/// ROS field type → the serde format our struct must have.
fn ros_format(ty: &str) -> Format {
    if let Some(inner) = ty.strip_suffix("[]") {
        return Format::Seq(Box::new(ros_format(inner)));
    }
    match ty {
        "float64" => Format::F64,
        "uint64" => Format::U64,
        "uint32" => Format::U32,
        "int32" => Format::I32,
        "bool" => Format::Bool,
        "string" => Format::Str,
        "std_msgs/Header" => Format::TypeName("Header".into()),
        "builtin_interfaces/Time" => Format::TypeName("Time".into()),
        other => Format::TypeName(other.rsplit('/').next().unwrap().into()),
    }
}

/// (name, type) per field, in order.
fn parse_msg(text: &str) -> Vec<(String, String)> {
    msgs::fields(text)
        .into_iter()
        .map(|(t, n)| (n.to_string(), t.to_string()))
        .collect()
}

fn registry() -> Registry {
    let mut tracer = Tracer::new(TracerConfig::default());
    let samples = Samples::new();
    tracer.trace_type::<WindCondition>(&samples).unwrap();
    tracer.trace_type::<TurbineStates>(&samples).unwrap();
    tracer.trace_type::<YawSetpoints>(&samples).unwrap();
    tracer.trace_type::<Decision>(&samples).unwrap();
    tracer.registry().unwrap()
}

fn assert_struct(registry: &Registry, rust_name: &str, fields: &[(String, String)]) {
    let Some(ContainerFormat::Struct(rust)) = registry.get(rust_name) else {
        panic!("{rust_name} is not traced as a struct");
    };
    let rust: Vec<(String, Format)> = rust
        .iter()
        .map(|f| (f.name.clone(), f.value.clone()))
        .collect();
    let msg: Vec<(String, Format)> = fields
        .iter()
        .map(|(n, t)| (n.clone(), ros_format(t)))
        .collect();
    assert_eq!(rust, msg, "{rust_name} differs from its .msg definition");
}

#[test]
fn rust_types_match_the_msg_files() {
    let registry = registry();
    for (ros_name, text) in msgs::DEFINITIONS {
        let name = ros_name.rsplit('/').next().unwrap();
        let file = std::fs::read_to_string(format!("msg/{name}.msg")).unwrap();
        assert_eq!(
            file, text,
            "{name}: the built-in definition is msg/{name}.msg"
        );
        assert_struct(&registry, name, &parse_msg(text));
    }
    // The standard types the messages depend on.
    let header = [("stamp", "builtin_interfaces/Time"), ("frame_id", "string")];
    assert_struct(
        &registry,
        "Header",
        &header.map(|(n, t)| (n.into(), t.into())),
    );
    let time = [("sec", "int32"), ("nanosec", "uint32")];
    assert_struct(&registry, "Time", &time.map(|(n, t)| (n.into(), t.into())));
}

#[test]
fn the_contract_has_not_moved() {
    // WindCondition, TurbineState(s) and YawSetpoints are a fixed wire contract: new fields only
    // at the end, with a version note. This pins their current field order.
    let names = |text: &str| parse_msg(text).into_iter().map(|f| f.0).collect::<Vec<_>>();
    assert_eq!(
        names(msgs::DEFINITIONS[0].1),
        ["header", "speed", "direction", "turbulence_intensity"]
    );
    assert_eq!(
        names(msgs::DEFINITIONS[1].1),
        [
            "turbine_id",
            "available",
            "yaw_offset",
            "power",
            "wind_speed"
        ]
    );
    assert_eq!(names(msgs::DEFINITIONS[2].1), ["header", "turbines"]);
    assert_eq!(
        names(msgs::DEFINITIONS[3].1),
        [
            "header",
            "wind_direction",
            "turbine_ids",
            "yaw_offset",
            "nacelle_heading"
        ]
    );
}

#[test]
fn ros2msg_schemas_carry_every_dependency_once() {
    let schema = msgs::ros2msg_schema("wakesteer_msgs/msg/Decision");
    let sep = "=".repeat(80);
    assert!(schema.starts_with(msgs::DEFINITIONS[4].1));
    for dep in [
        "MSG: std_msgs/Header\n",
        "MSG: builtin_interfaces/Time\n",
        "MSG: wakesteer_msgs/WindCondition\n",
    ] {
        assert_eq!(schema.matches(dep).count(), 1, "{dep}");
        assert!(schema.contains(&format!("{sep}\n{dep}")));
    }
    let states = msgs::ros2msg_schema("wakesteer_msgs/msg/TurbineStates");
    assert!(states.contains("MSG: wakesteer_msgs/TurbineState\n"));
}
