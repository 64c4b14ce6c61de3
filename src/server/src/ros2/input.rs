//! The input topics' messages as the people of one scene: `TrackedObjects` (objects whose most
//! probable label is one of `ros2.labels`) and `People` (every person, named by `name`). What
//! the output carries over from the input (ids, kinematics, shape) stays with each person.

use std::collections::HashSet;

use neurosym_ros2::cdr::{self, CdrError};
use neurosym_ros2::msg::builtin::Header;
use neurosym_ros2::msg::geometry::{
    AccelWithCovariance, Point, Pose, PoseWithCovariance, Quaternion, Twist, TwistWithCovariance,
    Vector3,
};
use neurosym_ros2::msg::people::{People, Person as RosPerson};
use neurosym_ros2::msg::perception::{ObjectClassification, Shape, Uuid};
use neurosym_ros2::msg::tracked::{TrackedObject, TrackedObjects};

/// Which input type a topic carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    /// `autoware_perception_msgs/TrackedObjects`.
    TrackedObjects,
    /// `people_msgs/People`.
    People,
}

impl InputKind {
    /// Its name in counters and metrics.
    pub fn name(self) -> &'static str {
        match self {
            InputKind::TrackedObjects => "tracked_objects",
            InputKind::People => "people",
        }
    }
}

/// A person of one message, with what the output carries over.
#[derive(Debug, Clone, PartialEq)]
pub struct Person {
    /// The track's id on the wire: the UUID in hex, or the person's name.
    pub track: String,
    /// The output's object id.
    pub object_id: Uuid,
    /// How likely the object exists.
    pub existence_probability: f32,
    /// Its classification.
    pub classification: Vec<ObjectClassification>,
    /// Pose now (the position is the forecast's start).
    pub pose: PoseWithCovariance,
    /// Velocity now.
    pub twist: TwistWithCovariance,
    /// Acceleration now.
    pub acceleration: AccelWithCovariance,
    /// Shape.
    pub shape: Shape,
}

impl Person {
    /// Its position.
    pub fn position(&self) -> Point {
        self.pose.pose.position
    }
}

/// One message's people.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// Stamp and frame.
    pub header: Header,
    /// The people taken, in message order.
    pub people: Vec<Person>,
    /// Objects left out for their label (not people).
    pub ignored: usize,
    /// Objects left out for a label the type does not define.
    pub unknown_label: usize,
    /// Objects left out for a NaN or infinite position, or an id repeated in the message.
    pub bad_value: usize,
}

/// Decodes a payload of `kind`, taking the objects labelled one of `labels` as people.
pub fn decode(kind: InputKind, payload: &[u8], labels: &[u8]) -> Result<Scene, CdrError> {
    let (header, people) = match kind {
        InputKind::TrackedObjects => {
            let msg: TrackedObjects = cdr::decode(payload)?;
            let mut scene = Scene::default();
            let people = msg
                .objects
                .into_iter()
                .filter_map(|o| tracked_person(o, labels, &mut scene))
                .collect::<Vec<_>>();
            return Ok(finish(msg.header, people, scene));
        }
        InputKind::People => {
            let msg: People = cdr::decode(payload)?;
            (
                msg.header,
                msg.people.into_iter().map(named_person).collect(),
            )
        }
    };
    Ok(finish(header, people, Scene::default()))
}

/// Leaves out people with non-finite positions or repeated tracks.
fn finish(header: Header, people: Vec<Person>, mut scene: Scene) -> Scene {
    let mut seen = HashSet::new();
    scene.header = header;
    for person in people {
        let p = person.position();
        if ![p.x, p.y, p.z].iter().all(|v| v.is_finite()) || !seen.insert(person.track.clone()) {
            scene.bad_value += 1;
            continue;
        }
        scene.people.push(person);
    }
    scene
}

fn tracked_person(o: TrackedObject, labels: &[u8], scene: &mut Scene) -> Option<Person> {
    let label = o
        .classification
        .iter()
        .max_by(|a, b| a.probability.total_cmp(&b.probability))
        .map_or(ObjectClassification::UNKNOWN, |c| c.label);
    if label > ObjectClassification::MAX_LABEL {
        scene.unknown_label += 1;
        return None;
    }
    if !labels.contains(&label) {
        scene.ignored += 1;
        return None;
    }
    let k = o.kinematics;
    Some(Person {
        track: o.object_id.hex(),
        object_id: o.object_id,
        existence_probability: o.existence_probability,
        classification: o.classification,
        pose: k.pose_with_covariance,
        twist: k.twist_with_covariance,
        acceleration: k.acceleration_with_covariance,
        shape: o.shape,
    })
}

/// A person's footprint when the message gives none: a cylinder 0.6 m wide, 1.7 m tall.
const PERSON_SIZE: Vector3 = Vector3 {
    x: 0.6,
    y: 0.6,
    z: 1.7,
};

fn named_person(p: RosPerson) -> Person {
    let v = p.velocity;
    let heading = if v.x == 0.0 && v.y == 0.0 {
        Quaternion::default()
    } else {
        Quaternion::yaw(v.y.atan2(v.x))
    };
    Person {
        object_id: Uuid::from_name(&p.name),
        track: p.name,
        existence_probability: p.reliability.clamp(0.0, 1.0) as f32,
        classification: vec![ObjectClassification {
            label: ObjectClassification::PEDESTRIAN,
            probability: 1.0,
        }],
        pose: PoseWithCovariance {
            pose: Pose {
                position: p.position,
                orientation: heading,
            },
            ..Default::default()
        },
        twist: TwistWithCovariance {
            twist: Twist {
                linear: Vector3 {
                    x: v.x,
                    y: v.y,
                    z: v.z,
                },
                ..Default::default()
            },
            ..Default::default()
        },
        acceleration: AccelWithCovariance::default(),
        shape: Shape {
            kind: Shape::CYLINDER,
            dimensions: PERSON_SIZE,
            ..Default::default()
        },
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap
mod tests {
    use neurosym_ros2::msg::tracked::TrackedObjectKinematics;

    use super::*;

    fn object(id: u8, label: u8, x: f64) -> TrackedObject {
        let mut o = TrackedObject {
            object_id: Uuid { uuid: [id; 16] },
            classification: vec![ObjectClassification {
                label,
                probability: 0.9,
            }],
            kinematics: TrackedObjectKinematics::default(),
            ..Default::default()
        };
        o.kinematics.pose_with_covariance.pose.position.x = x;
        o
    }

    #[test]
    fn pedestrians_are_taken_and_the_rest_counted() {
        let msg = TrackedObjects {
            header: Header {
                frame_id: "map".into(),
                ..Default::default()
            },
            objects: vec![
                object(1, 7, 1.0),
                object(2, 1, 2.0),
                object(3, 42, 3.0),
                object(4, 7, f64::NAN),
                object(1, 7, 5.0),
            ],
        };
        let bytes = cdr::encode(&msg).unwrap();
        let scene = decode(InputKind::TrackedObjects, &bytes, &[7]).unwrap();
        assert_eq!(scene.people.len(), 1);
        assert_eq!(scene.people[0].track, "01".repeat(16));
        assert_eq!(
            (scene.ignored, scene.unknown_label, scene.bad_value),
            (1, 1, 2)
        );
    }

    #[test]
    fn people_are_named_and_face_their_velocity() {
        let msg = People {
            header: Header::default(),
            people: vec![RosPerson {
                name: "alice".into(),
                position: Point {
                    x: 1.0,
                    y: 2.0,
                    z: 0.0,
                },
                velocity: Point {
                    x: 0.0,
                    y: 1.0,
                    z: 0.0,
                },
                reliability: 0.8,
                ..Default::default()
            }],
        };
        let scene = decode(InputKind::People, &cdr::encode(&msg).unwrap(), &[7]).unwrap();
        let p = &scene.people[0];
        assert_eq!(p.track, "alice");
        assert_eq!(p.object_id, Uuid::from_name("alice"));
        let q = p.pose.pose.orientation;
        assert!((q.z - (std::f64::consts::FRAC_PI_4).sin()).abs() < 1e-12);
    }
}
