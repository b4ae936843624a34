//! Stage 3: the skeleton, a forest of named bones in image pixels.
//!
//! A [`Bone`] has a unique `name`, an optional `parent` (by name), a `head` (the joint it
//! rotates about), a `tail` and an optional `smoothness` in pixels (the weights' falloff
//! length; when absent the rig-wide default of [`crate::weights::WeightOptions`] is used).
//! Coordinates are image pixels: x to the right, y down, origin at the top-left corner.
//! A bone whose head equals its tail is a *point handle*.
//!
//! The JSON form, read by the JS API and the command line, is exactly
//! `{"bones": [{"name": ..., "parent": ..., "head": [x, y], "tail": [x, y], "smoothness": s}]}`
//! with `parent` and `smoothness` optional, unknown fields refused and bones in any order
//! (parents need not come first). [`Skeleton::order`] gives a parent-first order.
//!
//! ```
//! use sprite_rig::skeleton::{Skeleton, SkeletonError};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let json = r#"{"bones": [
//!     {"name": "neck", "parent": "body", "head": [75, 118], "tail": [58, 45], "smoothness": 12},
//!     {"name": "body", "head": [85, 140], "tail": [195, 140]}
//! ]}"#;
//! let skeleton = Skeleton::from_json(json)?;
//! let body = skeleton.index_of("body").ok_or("no body")?;
//! let neck = skeleton.index_of("neck").ok_or("no neck")?;
//! assert_eq!(skeleton.parent_of(neck), Some(body));
//! assert_eq!(skeleton.order(), &[body, neck]); // parents first
//!
//! // Validation errors are typed and say what is wrong.
//! let err = Skeleton::from_json(r#"{"bones": [{"name": "a", "parent": "a", "head": [0, 0], "tail": [1, 0]}]}"#)
//!     .unwrap_err();
//! assert!(matches!(err, SkeletonError::Cycle { .. }));
//! assert_eq!(err.to_string(), "bones form a cycle: a -> a");
//! # Ok(())
//! # }
//! ```

use crate::json::{FromJson, JsonError, Reader, ToJson, Writer};
use crate::limits::{Limit, LimitError, MAX_BONES};
use glam::Vec2;
use std::collections::HashMap;
use std::fmt;

/// One bone, in image pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct Bone {
    /// Unique, non-empty name.
    pub name: String,
    /// Name of the parent bone, or `None` for a root.
    pub parent: Option<String>,
    /// The joint the bone rotates about, `[x, y]` in JSON.
    pub head: Vec2,
    /// The other end of the bone, `[x, y]` in JSON; equal to `head` for a point handle.
    pub tail: Vec2,
    /// Falloff length of this bone's weights in pixels (must be > 0), or `None` for the
    /// rig-wide default.
    pub smoothness: Option<f32>,
}

impl Bone {
    /// A root bone from `head` to `tail` with the default smoothness.
    #[must_use]
    pub fn new(name: impl Into<String>, head: Vec2, tail: Vec2) -> Self {
        Self {
            name: name.into(),
            parent: None,
            head,
            tail,
            smoothness: None,
        }
    }

    /// The same bone with a parent.
    #[must_use]
    pub fn with_parent(mut self, parent: impl Into<String>) -> Self {
        self.parent = Some(parent.into());
        self
    }

    /// The same bone with its own smoothness in pixels.
    #[must_use]
    pub fn with_smoothness(mut self, smoothness: f32) -> Self {
        self.smoothness = Some(smoothness);
        self
    }

    /// Whether head and tail coincide (a point handle).
    #[must_use]
    pub fn is_point(&self) -> bool {
        self.head == self.tail
    }

    /// Straight-line distance from `p` to the bone's segment, in pixels.
    #[must_use]
    pub fn distance_to(&self, p: Vec2) -> f32 {
        segment_distance(self.head, self.tail, p)
    }
}

/// Distance from `p` to the segment `a`-`b` (a point when they coincide).
#[must_use]
pub fn segment_distance(a: Vec2, b: Vec2, p: Vec2) -> f32 {
    // In f64: with coordinates near 1e24 the f32 squared length overflows and the
    // projection became inf / inf = NaN (found by fuzzing).
    let (a, b, p) = (a.as_dvec2(), b.as_dvec2(), p.as_dvec2());
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t).distance(p) as f32
}

const BONE_FIELDS: &[&str] = &["name", "parent", "head", "tail", "smoothness"];

impl FromJson for Bone {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        let (mut name, mut parent, mut head, mut tail, mut smoothness) =
            (None, None, None, None, None);
        r.object("struct Bone", |r, key| match key {
            "name" => r.field(&mut name, key),
            "parent" => r.field(&mut parent, key),
            "head" => r.field::<[f32; 2]>(&mut head, key),
            "tail" => r.field::<[f32; 2]>(&mut tail, key),
            "smoothness" => r.field(&mut smoothness, key),
            _ => Err(r.unknown_field(key, BONE_FIELDS)),
        })?;
        Ok(Self {
            name: r.required(name, "name")?,
            parent: parent.flatten(),
            head: Vec2::from(r.required(head, "head")?),
            tail: Vec2::from(r.required(tail, "tail")?),
            smoothness: smoothness.flatten(),
        })
    }
}

impl ToJson for Bone {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("name", &self.name)
                .field_opt("parent", &self.parent)
                .field("head", &self.head.to_array())
                .field("tail", &self.tail.to_array())
                .field_opt("smoothness", &self.smoothness);
        });
    }
}

/// The skeleton JSON, checked by [`Skeleton::new`]; its error is placed at the end of the
/// skeleton's object.
impl FromJson for Skeleton {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        let bones = read_bones(r)?;
        Skeleton::new(bones).map_err(|e| match e {
            SkeletonError::Limit(limit) => r.limit_error(e.to_string(), limit),
            e => r.error(e.to_string()),
        })
    }
}

impl ToJson for Skeleton {
    fn to_json(&self, w: &mut Writer) {
        write_bones(&self.bones, w);
    }
}

/// The skeleton JSON: `{"bones": [...]}`, nothing else.
fn read_bones(r: &mut Reader<'_>) -> Result<Vec<Bone>, JsonError> {
    let mut bones = None;
    r.object("struct SkeletonJson", |r, key| match key {
        "bones" => r.field(&mut bones, key),
        _ => Err(r.unknown_field(key, &["bones"])),
    })?;
    r.required(bones, "bones")
}

/// Writes the skeleton JSON of `bones`.
fn write_bones(bones: &[Bone], w: &mut Writer) {
    w.object(|o| {
        o.field("bones", bones);
    });
}

/// Why a skeleton was refused.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SkeletonError {
    /// The JSON could not be read (syntax, wrong type, missing or unknown field).
    Json {
        /// What the JSON reader said, including its line and column.
        message: String,
        /// 1-based line of the error (0 when unknown).
        line: usize,
        /// 1-based column of the error (0 when unknown).
        column: usize,
    },
    /// A bone's name is empty.
    EmptyName {
        /// Position of the bone in the list.
        index: usize,
    },
    /// Two bones share a name.
    DuplicateName {
        /// The repeated name.
        name: String,
    },
    /// A bone names a parent that does not exist.
    UnknownParent {
        /// The bone.
        bone: String,
        /// The missing parent's name.
        parent: String,
    },
    /// Parent links form a cycle.
    Cycle {
        /// The bones of the cycle, each followed by its parent, the first repeated at the end.
        names: Vec<String>,
    },
    /// A coordinate or smoothness is NaN or infinite.
    NonFinite {
        /// The bone.
        bone: String,
        /// Which field: `head`, `tail` or `smoothness`.
        field: &'static str,
    },
    /// A smoothness is not above 0.
    BadSmoothness {
        /// The bone.
        bone: String,
        /// The value given.
        value: f32,
    },
    /// More bones than [`MAX_BONES`].
    Limit(LimitError),
}

impl fmt::Display for SkeletonError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SkeletonError::Json { message, .. } => write!(f, "invalid skeleton JSON: {message}"),
            SkeletonError::EmptyName { index } => {
                write!(f, "bone {index} has an empty name")
            }
            SkeletonError::DuplicateName { name } => {
                write!(f, "two bones are named \"{name}\"")
            }
            SkeletonError::UnknownParent { bone, parent } => {
                write!(f, "bone \"{bone}\" has unknown parent \"{parent}\"")
            }
            SkeletonError::Cycle { names } => {
                write!(f, "bones form a cycle: {}", names.join(" -> "))
            }
            SkeletonError::NonFinite { bone, field } => {
                write!(f, "bone \"{bone}\" has a non-finite {field}")
            }
            SkeletonError::BadSmoothness { bone, value } => {
                write!(
                    f,
                    "bone \"{bone}\" has smoothness {value}: it must be above 0"
                )
            }
            SkeletonError::Limit(e) => write!(f, "too many bones: {e}"),
        }
    }
}

impl std::error::Error for SkeletonError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SkeletonError::Limit(e) => Some(e),
            _ => None,
        }
    }
}

/// A validated skeleton: unique names, known parents, no cycles, finite coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Skeleton {
    bones: Vec<Bone>,
    parents: Vec<Option<usize>>,
    order: Vec<usize>,
    by_name: HashMap<String, usize>,
}

impl Skeleton {
    /// Validates a list of bones (any order).
    ///
    /// # Errors
    /// The first [`SkeletonError`] found, checked in this order: the bone count limit,
    /// then per bone (in list order) empty name, non-finite values, smoothness, duplicate
    /// name; then unknown parents, then cycles.
    pub fn new(bones: Vec<Bone>) -> Result<Self, SkeletonError> {
        if bones.len() > MAX_BONES {
            return Err(SkeletonError::Limit(LimitError {
                limit: Limit::Bones,
                value: bones.len() as u64,
                max: MAX_BONES as u64,
            }));
        }
        let mut by_name = HashMap::with_capacity(bones.len());
        for (index, bone) in bones.iter().enumerate() {
            if bone.name.is_empty() {
                return Err(SkeletonError::EmptyName { index });
            }
            let non_finite = |field| SkeletonError::NonFinite {
                bone: bone.name.clone(),
                field,
            };
            if !bone.head.is_finite() {
                return Err(non_finite("head"));
            }
            if !bone.tail.is_finite() {
                return Err(non_finite("tail"));
            }
            if let Some(s) = bone.smoothness {
                if !s.is_finite() {
                    return Err(non_finite("smoothness"));
                }
                if s <= 0.0 {
                    return Err(SkeletonError::BadSmoothness {
                        bone: bone.name.clone(),
                        value: s,
                    });
                }
            }
            if by_name.insert(bone.name.clone(), index).is_some() {
                return Err(SkeletonError::DuplicateName {
                    name: bone.name.clone(),
                });
            }
        }
        let mut parents = Vec::with_capacity(bones.len());
        for bone in &bones {
            let parent = match &bone.parent {
                None => None,
                Some(p) => match by_name.get(p) {
                    Some(&i) => Some(i),
                    None => {
                        return Err(SkeletonError::UnknownParent {
                            bone: bone.name.clone(),
                            parent: p.clone(),
                        })
                    }
                },
            };
            parents.push(parent);
        }
        let order = parent_first_order(&bones, &parents)?;
        Ok(Self {
            bones,
            parents,
            order,
            by_name,
        })
    }

    /// Parses and validates the skeleton JSON (see the module docs).
    ///
    /// # Errors
    /// [`SkeletonError::Json`] for malformed JSON, or any error of [`Skeleton::new`].
    pub fn from_json(json: &str) -> Result<Self, SkeletonError> {
        let mut r = Reader::new(json);
        let bones = read_bones(&mut r)
            .and_then(|bones| r.end().map(|()| bones))
            .map_err(|e| SkeletonError::Json {
                message: e.to_string(),
                line: e.line(),
                column: e.column(),
            })?;
        Self::new(bones)
    }

    /// The skeleton as JSON, in the same form [`Skeleton::from_json`] reads.
    #[must_use]
    pub fn to_json(&self) -> String {
        let mut w = Writer::new();
        write_bones(&self.bones, &mut w);
        w.finish()
    }

    /// The bones, in the order they were given.
    #[must_use]
    pub fn bones(&self) -> &[Bone] {
        &self.bones
    }

    /// Number of bones.
    #[must_use]
    pub fn len(&self) -> usize {
        self.bones.len()
    }

    /// Whether there are no bones.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.bones.is_empty()
    }

    /// The bone at `index`.
    #[must_use]
    pub fn bone(&self, index: usize) -> Option<&Bone> {
        self.bones.get(index)
    }

    /// Index of the bone named `name`.
    #[must_use]
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).copied()
    }

    /// Index of the parent of bone `index` (`None` for roots and out-of-range indices).
    #[must_use]
    pub fn parent_of(&self, index: usize) -> Option<usize> {
        self.parents.get(index).copied().flatten()
    }

    /// Indices of the children of bone `index`, in list order.
    #[must_use]
    pub fn children_of(&self, index: usize) -> Vec<usize> {
        self.parents
            .iter()
            .enumerate()
            .filter(|(_, p)| **p == Some(index))
            .map(|(i, _)| i)
            .collect()
    }

    /// Every bone index, parents before their children (roots in list order, then a
    /// breadth-first walk).
    #[must_use]
    pub fn order(&self) -> &[usize] {
        &self.order
    }
}

/// Parent-first order, or the first cycle found.
fn parent_first_order(
    bones: &[Bone],
    parents: &[Option<usize>],
) -> Result<Vec<usize>, SkeletonError> {
    let n = bones.len();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, p) in parents.iter().enumerate() {
        if let Some(children_of_p) = p.and_then(|p| children.get_mut(p)) {
            children_of_p.push(i);
        }
    }
    let mut order = Vec::with_capacity(n);
    let mut queue: std::collections::VecDeque<usize> =
        (0..n).filter(|&i| parents.get(i) == Some(&None)).collect();
    let mut placed = vec![false; n];
    while let Some(i) = queue.pop_front() {
        order.push(i);
        if let Some(flag) = placed.get_mut(i) {
            *flag = true;
        }
        if let Some(c) = children.get(i) {
            queue.extend(c.iter().copied());
        }
    }
    if order.len() == n {
        return Ok(order);
    }
    // Some bone never hangs from a root: follow its parents until one repeats.
    let start = placed.iter().position(|&p| !p).unwrap_or(0);
    let mut seen = vec![usize::MAX; n];
    let mut path = Vec::new();
    let mut current = Some(start);
    while let Some(i) = current {
        match seen.get(i) {
            Some(&pos) if pos != usize::MAX => {
                let names = path
                    .get(pos..)
                    .unwrap_or_default()
                    .iter()
                    .chain(path.get(pos))
                    .filter_map(|&j: &usize| bones.get(j).map(|b| b.name.clone()))
                    .collect();
                return Err(SkeletonError::Cycle { names });
            }
            Some(_) => {}
            None => break,
        }
        if let Some(slot) = seen.get_mut(i) {
            *slot = path.len();
        }
        path.push(i);
        current = parents.get(i).copied().flatten();
    }
    // Unreachable for a consistent parent list; report what was walked.
    Err(SkeletonError::Cycle {
        names: path
            .iter()
            .filter_map(|&j| bones.get(j).map(|b| b.name.clone()))
            .collect(),
    })
}
