//! A forecast as ROS 2 output: `PredictedObjects` (per person its modes as `PredictedPath`s
//! with confidences, the input's id, kinematics and shape carried over, the input's header) and
//! a `MarkerArray` (a line strip per path, its opacity the path's confidence relative to the
//! person's most likely one, gone after `ros2.marker_lifetime_s`).

use std::collections::HashMap;

use neurosym_proto::{Forecast, Point2};
use neurosym_ros2::msg::builtin::{Duration, Header};
use neurosym_ros2::msg::geometry::{Point, Pose, Quaternion, Vector3};
use neurosym_ros2::msg::predicted::{
    PredictedObject, PredictedObjectKinematics, PredictedObjects, PredictedPath,
};
use neurosym_ros2::msg::visualization::{ColorRgba, Marker, MarkerArray};

use crate::ros2::input::Person;

/// The people of the input message, by history id, and its header.
#[derive(Debug, Clone)]
pub struct InputContext {
    /// The input's header (the output's stamp and frame).
    pub header: Header,
    /// The people, each with the history id its forecast carries.
    pub people: Vec<(String, Person)>,
}

/// A line strip's width, metres.
const LINE_WIDTH: f64 = 0.06;
/// The markers' colour (opacity set per path).
const COLOUR: ColorRgba = ColorRgba {
    r: 0.12,
    g: 0.56,
    b: 1.0,
    a: 1.0,
};
/// The markers' namespace.
const MARKER_NS: &str = "neurosym";

/// The poses of a path that starts at `start`: the start, then every point, each facing the
/// way to the next (the last keeps the last heading).
fn poses(start: Point, points: &[Point2]) -> Vec<Pose> {
    let mut xy = vec![[start.x, start.y]];
    xy.extend_from_slice(points);
    let mut heading = 0.0;
    (0..xy.len())
        .map(|i| {
            if let Some(next) = xy.get(i + 1) {
                let (dx, dy) = (next[0] - xy[i][0], next[1] - xy[i][1]);
                if dx != 0.0 || dy != 0.0 {
                    heading = dy.atan2(dx);
                }
            }
            Pose {
                position: Point {
                    x: xy[i][0],
                    y: xy[i][1],
                    z: start.z,
                },
                orientation: Quaternion::yaw(heading),
            }
        })
        .collect()
}

/// `PredictedObjects` of `forecast` for the people of `input`.
pub fn predicted_objects(forecast: &Forecast, input: &InputContext) -> PredictedObjects {
    let by_id: HashMap<&str, &Person> = input
        .people
        .iter()
        .map(|(id, p)| (id.as_str(), p))
        .collect();
    let time_step = Duration::from_seconds(forecast.time_step);
    let objects = forecast
        .agents
        .iter()
        .filter_map(|agent| {
            let person = by_id.get(agent.id.as_str())?;
            let start = person.position();
            let predicted_paths = agent
                .modes
                .iter()
                .map(|mode| PredictedPath {
                    path: poses(start, &mode.path),
                    time_step,
                    confidence: mode.confidence as f32,
                })
                .collect();
            Some(PredictedObject {
                object_id: person.object_id,
                existence_probability: person.existence_probability,
                classification: person.classification.clone(),
                kinematics: PredictedObjectKinematics {
                    initial_pose_with_covariance: person.pose,
                    initial_twist_with_covariance: person.twist,
                    initial_acceleration_with_covariance: person.acceleration,
                    predicted_paths,
                },
                shape: person.shape.clone(),
            })
        })
        .collect();
    PredictedObjects {
        header: input.header.clone(),
        objects,
    }
}

/// The `MarkerArray` of `predicted`: one line strip per path.
pub fn markers(predicted: &PredictedObjects, lifetime_s: f64) -> MarkerArray {
    let lifetime = Duration::from_seconds(lifetime_s);
    let mut markers = Vec::new();
    for object in &predicted.objects {
        let paths = &object.kinematics.predicted_paths;
        let best = paths.iter().map(|p| p.confidence).fold(0.0f32, f32::max);
        for path in paths {
            let a = if best > 0.0 {
                path.confidence / best
            } else {
                1.0
            };
            markers.push(Marker {
                header: predicted.header.clone(),
                ns: MARKER_NS.into(),
                id: i32::try_from(markers.len()).unwrap_or(i32::MAX),
                kind: Marker::LINE_STRIP,
                action: Marker::ADD,
                pose: Pose::default(),
                scale: Vector3 {
                    x: LINE_WIDTH,
                    y: 0.0,
                    z: 0.0,
                },
                color: ColorRgba { a, ..COLOUR },
                lifetime,
                points: path.path.iter().map(|p| p.position).collect(),
                ..Default::default()
            });
        }
    }
    MarkerArray { markers }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap
mod tests {
    use neurosym_proto::{AgentForecast, ModelRef, PathMode};
    use neurosym_ros2::msg::geometry::PoseWithCovariance;
    use neurosym_ros2::msg::perception::Uuid;

    use super::*;

    fn person(x: f64) -> Person {
        let mut pose = PoseWithCovariance::default();
        pose.pose.position = Point { x, y: 0.0, z: 0.5 };
        Person {
            track: "t".into(),
            object_id: Uuid { uuid: [9; 16] },
            existence_probability: 0.9,
            classification: Vec::new(),
            pose,
            twist: Default::default(),
            acceleration: Default::default(),
            shape: Default::default(),
        }
    }

    #[test]
    fn paths_start_at_the_person_and_carry_the_confidences() {
        let input = InputContext {
            header: Header {
                frame_id: "map".into(),
                ..Default::default()
            },
            people: vec![("t~1".into(), person(1.0))],
        };
        let mut forecast = Forecast {
            version: 1,
            request_id: "r".into(),
            stamp: 0.0,
            frame_id: "map".into(),
            model: ModelRef {
                name: "cv".into(),
                version: "1".into(),
            },
            time_step: 0.4,
            horizon: 2,
            agents: Vec::new(),
            interactions: None,
            warnings: Vec::new(),
            timings: Default::default(),
        };
        forecast.agents = vec![AgentForecast {
            id: "t~1".into(),
            samples: Vec::new(),
            modes: vec![
                PathMode {
                    confidence: 0.75,
                    path: vec![[1.4, 0.0], [1.8, 0.0]],
                },
                PathMode {
                    confidence: 0.25,
                    path: vec![[1.0, 0.4], [1.0, 0.8]],
                },
            ],
        }];
        let out = predicted_objects(&forecast, &input);
        assert_eq!(out.header.frame_id, "map");
        let object = &out.objects[0];
        assert_eq!(object.object_id.uuid, [9; 16]);
        let paths = &object.kinematics.predicted_paths;
        assert_eq!(paths.len(), 2);
        assert_eq!(paths[0].confidence, 0.75);
        assert_eq!(paths[0].time_step.nanosec, 400_000_000);
        let xs: Vec<f64> = paths[0].path.iter().map(|p| p.position.x).collect();
        assert_eq!(xs, [1.0, 1.4, 1.8]);
        assert!(paths[1].path.iter().all(|p| p.position.z == 0.5));
        // The second path heads +y: yaw π/2.
        assert!((paths[1].path[0].orientation.z - std::f64::consts::FRAC_PI_4.sin()).abs() < 1e-12);
        let m = markers(&out, 0.5);
        assert_eq!(m.markers.len(), 2);
        assert_eq!(m.markers[0].color.a, 1.0);
        assert!((m.markers[1].color.a - 1.0 / 3.0).abs() < 1e-6);
        assert_eq!(m.markers[1].points.len(), 3);
        assert_eq!(m.markers[1].lifetime.nanosec, 500_000_000);
    }
}
