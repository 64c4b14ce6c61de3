//! `visualization_msgs/MarkerArray`: line strips RViz draws (the same definition from Humble on:
//! rosbags' Humble and Jazzy type stores agree field for field).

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

/// `visualization_msgs/msg/Marker`.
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

/// `visualization_msgs/msg/MarkerArray`.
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
