//! JSON schemas (encoding `jsonschema`) of the log's topics.
//!
//! The Foxglove ones follow the field layout of Foxglove's published JSON schemas
//! (`foxglove.FrameTransforms`, `foxglove.SceneUpdate`, `foxglove.JointStates`,
//! `foxglove.RobotDescription` and the types they contain: `time`,
//! `duration`, `Vector3`, `Quaternion`, `Pose`, `Color`, `Point3`, `KeyValuePair` and the
//! primitives), with the same titles, property names, types and `required` lists, so Foxglove
//! recognises them by name and its panels can resolve every field. The descriptions are ours.
//! The `closedchain.*` schemas describe our own messages, for a model of `k` arms and `N` joints.

use serde_json::{Map, Value, json};

use super::fields::{FieldForm, LogTopic, grasp_keys};
use crate::io::signals::{SIGNALS, Width};

fn with_description(mut v: Value, description: &str) -> Value {
    if let Value::Object(m) = &mut v {
        m.insert("description".into(), Value::String(description.into()));
    }
    v
}

fn number(description: &str) -> Value {
    json!({ "type": "number", "description": description })
}

fn integer(description: &str) -> Value {
    json!({ "type": "integer", "minimum": 0, "description": description })
}

fn string(description: &str) -> Value {
    json!({ "type": "string", "description": description })
}

fn boolean(description: &str) -> Value {
    json!({ "type": "boolean", "description": description })
}

fn array(items: Value, description: &str) -> Value {
    json!({ "type": "array", "items": items, "description": description })
}

/// `{"title", "description", "type": "object", "properties", "required"}`; every property is
/// required unless listed in `optional`.
fn object(title: &str, description: &str, properties: Vec<(&str, Value)>, optional: &[&str]) -> Value {
    let required: Vec<Value> =
        properties.iter().filter(|(k, _)| !optional.contains(k)).map(|(k, _)| Value::String((*k).into())).collect();
    let props: Map<String, Value> = properties.into_iter().map(|(k, v)| (k.to_owned(), v)).collect();
    json!({
        "title": title,
        "description": description,
        "type": "object",
        "properties": props,
        "required": required,
    })
}

/// Foxglove `time`: `{sec ≥ 0, 0 ≤ nsec ≤ 999999999}`.
fn time(description: &str) -> Value {
    json!({
        "type": "object",
        "title": "time",
        "properties": {
            "sec": { "type": "integer", "minimum": 0 },
            "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 },
        },
        "description": description,
    })
}

/// Foxglove `duration`: `{sec, 0 ≤ nsec ≤ 999999999}` (`sec` may be negative).
fn duration(description: &str) -> Value {
    json!({
        "type": "object",
        "title": "duration",
        "properties": {
            "sec": { "type": "integer" },
            "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 },
        },
        "description": description,
    })
}

fn vector3(description: &str) -> Value {
    let c = |a: &str| number(&format!("{a} component"));
    object("foxglove.Vector3", description, vec![("x", c("x")), ("y", c("y")), ("z", c("z"))], &[])
}

fn point3(description: &str) -> Value {
    let c = |a: &str| number(&format!("{a} coordinate"));
    object("foxglove.Point3", description, vec![("x", c("x")), ("y", c("y")), ("z", c("z"))], &[])
}

fn quaternion(description: &str) -> Value {
    let c = |a: &str| number(&format!("{a} component"));
    object("foxglove.Quaternion", description, vec![("x", c("x")), ("y", c("y")), ("z", c("z")), ("w", c("w"))], &[])
}

fn pose(description: &str) -> Value {
    object(
        "foxglove.Pose",
        description,
        vec![("position", vector3("Position in 3D space")), ("orientation", quaternion("Orientation in 3D space"))],
        &[],
    )
}

fn color(description: &str) -> Value {
    let c = |a: &str| number(&format!("{a} in 0…1"));
    object(
        "foxglove.Color",
        description,
        vec![("r", c("Red")), ("g", c("Green")), ("b", c("Blue")), ("a", c("Alpha (opacity)"))],
        &[],
    )
}

fn colors(description: &str) -> Value {
    array(color("An RGBA color"), description)
}

fn indices(description: &str) -> Value {
    array(json!({ "type": "integer", "minimum": 0 }), description)
}

/// `foxglove.FrameTransforms`.
pub(super) fn frame_transforms() -> Value {
    let transform = object(
        "foxglove.FrameTransform",
        "Pose of a child frame in its parent frame",
        vec![
            ("timestamp", time("Time of the transform")),
            ("parent_frame_id", string("Parent frame")),
            ("child_frame_id", string("Child frame")),
            ("translation", vector3("Origin of the child frame in the parent frame")),
            ("rotation", quaternion("Orientation of the child frame in the parent frame")),
        ],
        &[],
    );
    object(
        "foxglove.FrameTransforms",
        "A list of frame transforms",
        vec![("transforms", array(transform, "Transforms"))],
        &[],
    )
}

fn scene_entity() -> Value {
    let kv = object(
        "foxglove.KeyValuePair",
        "A key and its value",
        vec![("key", string("Key")), ("value", string("Value"))],
        &[],
    );
    let arrow = object(
        "foxglove.ArrowPrimitive",
        "An arrow",
        vec![
            ("pose", pose("Tail position and orientation; the identity points the arrow along +x")),
            ("shaft_length", number("Shaft length")),
            ("shaft_diameter", number("Shaft diameter")),
            ("head_length", number("Head length")),
            ("head_diameter", number("Head diameter")),
            ("color", color("Arrow color")),
        ],
        &[],
    );
    let cube = object(
        "foxglove.CubePrimitive",
        "A box",
        vec![
            ("pose", pose("Centre and orientation of the box")),
            ("size", vector3("Edge lengths along the box's axes")),
            ("color", color("Box color")),
        ],
        &[],
    );
    let sphere = object(
        "foxglove.SpherePrimitive",
        "A sphere or ellipsoid",
        vec![
            ("pose", pose("Centre and orientation")),
            ("size", vector3("Diameters along each axis")),
            ("color", color("Sphere color")),
        ],
        &[],
    );
    let cylinder = object(
        "foxglove.CylinderPrimitive",
        "A cylinder, elliptic cylinder or truncated cone, flat faces normal to z",
        vec![
            ("pose", pose("Centre and orientation")),
            ("size", vector3("Size of the bounding box")),
            ("bottom_scale", number("Bottom face diameter over the bounding box's, 0…1")),
            ("top_scale", number("Top face diameter over the bounding box's, 0…1")),
            ("color", color("Cylinder color")),
        ],
        &[],
    );
    let line_type = json!({
        "title": "foxglove.LineType",
        "description": "How the points are joined",
        "oneOf": [
            { "title": "LINE_STRIP", "const": 0, "description": "0-1, 1-2, …" },
            { "title": "LINE_LOOP", "const": 1, "description": "0-1, 1-2, …, n-0" },
            { "title": "LINE_LIST", "const": 2, "description": "0-1, 2-3, …" },
        ],
    });
    let line = object(
        "foxglove.LinePrimitive",
        "Points joined by lines",
        vec![
            ("type", line_type),
            ("pose", pose("Origin of the points")),
            ("thickness", number("Line thickness")),
            ("scale_invariant", boolean("Thickness in screen pixels (true) or in world units (false)")),
            ("points", array(point3("A point"), "The points")),
            ("color", color("Color of the whole line, unless `colors` is given")),
            ("colors", colors("Per-point colors (empty, or one per point)")),
            ("indices", indices("Indices into `points` and `colors`; empty means 0…N−1")),
        ],
        &[],
    );
    let triangles = object(
        "foxglove.TriangleListPrimitive",
        "Triangles",
        vec![
            ("pose", pose("Origin of the vertices")),
            ("points", array(point3("A vertex"), "Vertices, three per triangle")),
            ("color", color("Color of the whole shape, unless `colors` is given")),
            ("colors", colors("Per-vertex colors (empty, or one per vertex)")),
            ("indices", indices("Indices into `points` and `colors`; empty means 0…N−1")),
        ],
        &[],
    );
    let text = object(
        "foxglove.TextPrimitive",
        "A text label",
        vec![
            ("pose", pose("Centre of the text and its orientation")),
            ("billboard", boolean("Always face the camera")),
            ("font_size", number("Height of a line of text")),
            ("scale_invariant", boolean("Font size in screen pixels (true) or in world units (false)")),
            ("color", color("Text color")),
            ("text", string("The text")),
        ],
        &[],
    );
    let model = object(
        "foxglove.ModelPrimitive",
        "A 3D model from a URL or embedded data",
        vec![
            ("pose", pose("Origin of the model")),
            ("scale", vector3("Scale along each axis")),
            ("color", color("Color used when `override_color` is true")),
            ("override_color", boolean("Use `color` instead of the model's materials")),
            ("url", string("URL of the model file (or give `data`)")),
            ("media_type", string("Media type of `data`, e.g. model/gltf-binary")),
            (
                "data",
                with_description(
                    json!({ "type": "string", "contentEncoding": "base64" }),
                    "Embedded model file (or give `url`)",
                ),
            ),
        ],
        &[],
    );
    object(
        "foxglove.SceneEntity",
        "A visual element of a 3D scene, made of primitives sharing one frame",
        vec![
            ("timestamp", time("Time of the entity")),
            ("frame_id", string("Frame of reference")),
            ("id", string("Identifier; replaces an earlier entity with the same id on the topic")),
            ("lifetime", duration("Time after `timestamp` at which the entity disappears; zero means never")),
            ("frame_locked", boolean("Follow `frame_id` as it moves (true) or stay put in the fixed frame (false)")),
            ("metadata", array(kv, "Key-value pairs about the entity; keys unique")),
            ("arrows", array(arrow, "Arrows")),
            ("cubes", array(cube, "Boxes")),
            ("spheres", array(sphere, "Spheres")),
            ("cylinders", array(cylinder, "Cylinders")),
            ("lines", array(line, "Lines")),
            ("triangles", array(triangles, "Triangle lists")),
            ("texts", array(text, "Text labels")),
            ("models", array(model, "Models")),
        ],
        &[],
    )
}

/// `foxglove.SceneUpdate`.
pub(super) fn scene_update() -> Value {
    let deletion_type = json!({
        "title": "foxglove.SceneEntityDeletionType",
        "description": "What to delete",
        "oneOf": [
            { "title": "MATCHING_ID", "const": 0, "description": "The entity with the given `id`" },
            { "title": "ALL", "const": 1, "description": "Every entity on the topic" },
        ],
    });
    let deletion = object(
        "foxglove.SceneEntityDeletion",
        "Removes entities published earlier",
        vec![
            ("timestamp", time("Only matching entities older than this are deleted")),
            ("type", deletion_type),
            ("id", string("The id to delete when `type` is MATCHING_ID")),
        ],
        &[],
    );
    object(
        "foxglove.SceneUpdate",
        "Entities to add, replace or delete in a 3D scene",
        vec![
            ("deletions", array(deletion, "Entities to delete")),
            ("entities", array(scene_entity(), "Entities to add or replace")),
        ],
        &[],
    )
}

/// `foxglove.JointStates`: `joints[]` of `foxglove.JointState` (only `name` required).
pub(super) fn foxglove_joint_states() -> Value {
    let joint = object(
        "foxglove.JointState",
        "The state of one joint",
        vec![
            ("name", string("Joint name, `arm{i}/<joint>` as in the arm's robot description")),
            ("position", number("Joint position, rad (revolute) or m (prismatic)")),
            ("velocity", number("Joint rate, rad/s or m/s")),
            ("acceleration", number("Joint acceleration, rad/s² or m/s² (not logged)")),
            ("effort", number("Joint torque applied, N·m or N")),
        ],
        &["position", "velocity", "acceleration", "effort"],
    );
    object(
        "foxglove.JointStates",
        "The state of every joint of the arms at one instant",
        vec![
            ("timestamp", time("Simulated time")),
            ("joints", array(joint, "Joint states, arms in order, base to tip")),
        ],
        &[],
    )
}

/// `foxglove.RobotDescription`.
pub(super) fn robot_description() -> Value {
    object(
        "foxglove.RobotDescription",
        "A robot description; its links are placed by the transform tree (/tf)",
        vec![
            ("url", string("URL of the description (empty: `data` holds it)")),
            ("format", string("Description format: `urdf`")),
            (
                "data",
                with_description(
                    json!({ "type": "string", "contentEncoding": "base64" }),
                    "The URDF, link and joint names prefixed `arm{i}/`",
                ),
            ),
        ],
        &[],
    )
}

fn own(title: &str, description: &str, mut properties: Vec<(&str, Value)>) -> Value {
    properties.insert(0, ("timestamp", time("Simulated time (equals the message's log time)")));
    let mut v = object(title, description, properties, &[]);
    if let Value::Object(m) = &mut v {
        m.insert("$comment".into(), Value::String(format!("closedchain {}", env!("CARGO_PKG_VERSION"))));
    }
    v
}

fn numbers(len: usize, description: &str) -> Value {
    let mut v = array(json!({ "type": "number" }), description);
    if let Value::Object(m) = &mut v {
        m.insert("minItems".into(), len.into());
        m.insert("maxItems".into(), len.into());
    }
    v
}

fn quaternion_own(description: &str) -> Value {
    let c = |a: &str| number(&format!("{a} component"));
    object("quaternion", description, vec![("x", c("x")), ("y", c("y")), ("z", c("z")), ("w", c("w"))], &[])
}

/// The schema of one of the own topics (`closedchain.*`) for `n` joints and `k` grasps, made
/// from its field table.
pub(super) fn own_topic(topic: &LogTopic, n: usize, k: usize) -> Value {
    let mut props: Vec<(String, Value)> = Vec::new();
    for f in topic.fields {
        match f.form {
            FieldForm::JointNames => {
                let mut names = array(json!({ "type": "string" }), f.description);
                if let Value::Object(m) = &mut names {
                    m.insert("minItems".into(), n.into());
                    m.insert("maxItems".into(), n.into());
                }
                props.push((f.key.into(), names));
            }
            FieldForm::Signal(i) => {
                let signal = &SIGNALS[i];
                let schema = match signal.width {
                    Width::One if signal.count => integer(f.description),
                    Width::One => number(f.description),
                    // As many as the scenario declares contacts.
                    Width::Contacts => array(json!({ "type": "number" }), f.description),
                    w => numbers(w.row_len(n, k, 0), f.description),
                };
                props.push((f.key.into(), schema));
            }
            FieldForm::Quaternion(_) => props.push((f.key.into(), quaternion_own(f.description))),
            FieldForm::Derived(_) => props.push((f.key.into(), number(f.description))),
            FieldForm::GraspScalars => {
                props.extend(grasp_keys(k).map(|(key, g)| (key, number(g.description))));
            }
        }
    }
    let (keys, values): (Vec<String>, Vec<Value>) = props.into_iter().unzip();
    own(topic.schema, topic.description, keys.iter().map(String::as_str).zip(values).collect())
}
