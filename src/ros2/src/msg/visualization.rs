//! `visualization_msgs/MarkerArray`: line strips RViz draws. Humble's `Marker` lacks the texture
//! and mesh-file fields later distros added, so it has a struct of its own.

use serde::{Deserialize, Serialize};

use crate::msg::builtin::{Duration, Header};
use crate::msg::geometry::{Point, Pose, Vector3};
use crate::ros_type::RosType;

/// `std_msgs/msg/ColorRGBA`, each channel 0..1.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ColorRgba {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Opacity.
    pub a: f32,
}

/// `sensor_msgs/msg/CompressedImage` (a marker's texture; empty here).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CompressedImage {
    /// Header.
    pub header: Header,
    /// `jpeg`, `png`, ….
    pub format: String,
    /// The image.
    pub data: Vec<u8>,
}

/// `visualization_msgs/msg/UVCoordinate`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct UvCoordinate {
    /// u.
    pub u: f32,
    /// v.
    pub v: f32,
}

/// `visualization_msgs/msg/MeshFile`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MeshFile {
    /// File name.
    pub filename: String,
    /// Contents.
    pub data: Vec<u8>,
}

/// `visualization_msgs/msg/Marker` (Jazzy and later).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    /// Stamp and frame.
    pub header: Header,
    /// Namespace: with `id`, what a later marker replaces.
    pub ns: String,
    /// Id within `ns`.
    pub id: i32,
    /// `LINE_STRIP` (4), ….
    #[serde(rename = "type")]
    pub kind: i32,
    /// `ADD` (0), `DELETE` (2), `DELETEALL` (3).
    pub action: i32,
    /// The points' frame within the header's.
    pub pose: Pose,
    /// A line strip's width in x.
    pub scale: Vector3,
    /// Colour.
    pub color: ColorRgba,
    /// How long RViz shows it; zero is forever.
    pub lifetime: Duration,
    /// Re-transform every frame.
    pub frame_locked: bool,
    /// The points.
    pub points: Vec<Point>,
    /// Per-point colours (empty: `color`).
    pub colors: Vec<ColorRgba>,
    /// Texture resource.
    pub texture_resource: String,
    /// Texture.
    pub texture: CompressedImage,
    /// Texture coordinates.
    pub uv_coordinates: Vec<UvCoordinate>,
    /// Text.
    pub text: String,
    /// Mesh resource.
    pub mesh_resource: String,
    /// Mesh file.
    pub mesh_file: MeshFile,
    /// Mesh materials.
    pub mesh_use_embedded_materials: bool,
}

impl Marker {
    /// `LINE_STRIP`.
    pub const LINE_STRIP: i32 = 4;
    /// `ADD`.
    pub const ADD: i32 = 0;
}

/// `visualization_msgs/msg/MarkerArray` (Jazzy and later).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}

impl RosType for MarkerArray {
    const NAME: &'static str = "visualization_msgs/msg/MarkerArray";
    const HASH: &'static str =
        "RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf";
}

/// Humble's `visualization_msgs/msg/Marker`: no texture, uv coordinates or mesh file.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HumbleMarker {
    /// Stamp and frame.
    pub header: Header,
    /// Namespace.
    pub ns: String,
    /// Id within `ns`.
    pub id: i32,
    /// Type.
    #[serde(rename = "type")]
    pub kind: i32,
    /// Action.
    pub action: i32,
    /// Pose.
    pub pose: Pose,
    /// Scale.
    pub scale: Vector3,
    /// Colour.
    pub color: ColorRgba,
    /// Lifetime.
    pub lifetime: Duration,
    /// Re-transform every frame.
    pub frame_locked: bool,
    /// The points.
    pub points: Vec<Point>,
    /// Per-point colours.
    pub colors: Vec<ColorRgba>,
    /// Text.
    pub text: String,
    /// Mesh resource.
    pub mesh_resource: String,
    /// Mesh materials.
    pub mesh_use_embedded_materials: bool,
}

impl From<Marker> for HumbleMarker {
    fn from(m: Marker) -> Self {
        Self {
            header: m.header,
            ns: m.ns,
            id: m.id,
            kind: m.kind,
            action: m.action,
            pose: m.pose,
            scale: m.scale,
            color: m.color,
            lifetime: m.lifetime,
            frame_locked: m.frame_locked,
            points: m.points,
            colors: m.colors,
            text: m.text,
            mesh_resource: m.mesh_resource,
            mesh_use_embedded_materials: m.mesh_use_embedded_materials,
        }
    }
}

/// Humble's `visualization_msgs/msg/MarkerArray`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HumbleMarkerArray {
    /// The markers.
    pub markers: Vec<HumbleMarker>,
}

impl From<MarkerArray> for HumbleMarkerArray {
    fn from(a: MarkerArray) -> Self {
        Self {
            markers: a.markers.into_iter().map(HumbleMarker::from).collect(),
        }
    }
}

impl RosType for HumbleMarkerArray {
    const NAME: &'static str = MarkerArray::NAME;
    const HASH: &'static str = MarkerArray::HASH;
}
