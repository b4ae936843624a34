//! Stage: animation — clips of keyed bone transforms, sampled into poses.
//!
//! A [`Clip`] has a track per bone (`rotate`, `translate`, `scale`, each a list of keys) and a
//! draw-order track. A key has a `time` in seconds, a value, and the [`Interpolation`] from it
//! to the next key: stepped, linear, or a cubic Bezier with two control points in the unit
//! square (`[x1, y1, x2, y2]`, the same form as CSS `cubic-bezier()`; x is the fraction of
//! time between the two keys, y the fraction of the value change). Rotation interpolates the
//! short way round (at most 180 degrees between two keys) unless a track sets
//! `shortestRotation: false`.
//!
//! [`Clip::sample`] gives the [`Pose`] at a time, looping or clamping ([`Wrap`]);
//! [`mix_poses`] crossfades two poses.
//!
//! ```
//! use sprite_rig::animation::{Clip, Wrap};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let clip = Clip::from_json(r#"{"name": "wave", "duration": 1,
//!   "bones": {"arm": {"rotate": [{"time": 0, "value": 0}, {"time": 1, "value": 90}]}}}"#)?;
//! let pose = clip.sample(0.5, Wrap::Clamp);
//! assert!((pose.bones["arm"].rotate - 45.0).abs() < 1e-4);
//! # Ok(())
//! # }
//! ```

use crate::json::{self, read_fields, FromJson, JsonError, Reader, ToJson, Writer};
use crate::skin::{BoneTransform, Pose};
use std::collections::BTreeMap;
use std::fmt;

/// Most keys one clip may hold, across all its tracks (defined in [`crate::limits`]).
pub use crate::limits::MAX_CLIP_KEYS;

/// How a key's value moves to the next key's.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Interpolation {
    /// Hold the value until the next key.
    Stepped,
    /// Straight line to the next key. The default.
    #[default]
    Linear,
    /// Cubic Bezier easing `[x1, y1, x2, y2]`, control points in the unit square, x in 0..=1.
    Bezier([f32; 4]),
}

impl Interpolation {
    /// The eased fraction (0..1 of the value change) at fraction `u` (0..1) of the time.
    #[must_use]
    pub fn ease(&self, u: f32) -> f32 {
        let u = u.clamp(0.0, 1.0);
        match *self {
            Interpolation::Stepped => 0.0,
            Interpolation::Linear => u,
            Interpolation::Bezier([x1, y1, x2, y2]) => {
                // Finite for finite y1, y2: their factors sum to at most 0.75.
                let s = solve_bezier_parameter(x1, x2, u);
                cubic(y1, y2, s)
            }
        }
    }
}

/// The turn from angle `a` to angle `b` (degrees) the short way, in `(-180, 180]`: from
/// `b - a`, or where that overflows `f32` (angles near `±f32::MAX`) from each angle's own
/// remainder modulo 360 (exact in f32), never NaN. Exports unwrap rotations with it.
pub(crate) fn short_delta(a: f32, b: f32) -> f32 {
    let d = b - a;
    if d.is_finite() {
        short_angle(d)
    } else {
        short_angle(b.rem_euclid(360.0) - a.rem_euclid(360.0))
    }
}

/// `v` rounded to `f32`, but a value past the `f32` range becomes `±f32::MAX`, not infinite.
fn saturate(v: f64) -> f32 {
    v.clamp(-f64::from(f32::MAX), f64::from(f32::MAX)) as f32
}

/// One coordinate of a cubic Bezier from 0 to 1 with inner control values `c1`, `c2`.
fn cubic(c1: f32, c2: f32, s: f32) -> f32 {
    let r = 1.0 - s;
    3.0 * r * r * s * c1 + 3.0 * r * s * s * c2 + s * s * s
}

fn cubic_derivative(c1: f32, c2: f32, s: f32) -> f32 {
    let r = 1.0 - s;
    3.0 * r * r * c1 + 6.0 * r * s * (c2 - c1) + 3.0 * s * s * (1.0 - c2)
}

/// The curve parameter whose x is `x` (x1, x2 in 0..=1 make x monotonic): Newton steps,
/// falling back to bisection. Both stop within a millionth of `x` itself, not of the unit:
/// near a vertical tangent at the start (`x1 = 0`) y grows like the square root of x, and an
/// error of 1e-6 in x there was an error of 0.0017 in y, a jump in the eased value at
/// x = 1e-6.
fn solve_bezier_parameter(x1: f32, x2: f32, x: f32) -> f32 {
    let tolerance = 1e-6 * x;
    let mut s = x;
    for _ in 0..8 {
        let err = cubic(x1, x2, s) - x;
        if err.abs() <= tolerance {
            return s;
        }
        let d = cubic_derivative(x1, x2, s);
        if d.abs() < 1e-6 {
            break;
        }
        s = (s - err / d).clamp(0.0, 1.0);
    }
    let (mut lo, mut hi) = (0.0f32, 1.0f32);
    for _ in 0..40 {
        s = 0.5 * (lo + hi);
        if cubic(x1, x2, s) < x {
            lo = s;
        } else {
            hi = s;
        }
    }
    s
}

/// A keyed value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Key<T> {
    /// Seconds from the clip's start.
    pub time: f32,
    /// The value at `time`.
    pub value: T,
    /// How the value moves to the next key's. Default linear.
    pub interpolation: Interpolation,
}

/// Keyed transforms of one bone. Every track is optional.
#[derive(Debug, Clone, PartialEq)]
pub struct BoneTrack {
    /// Rotation keys, degrees (clockwise on screen).
    pub rotate: Vec<Key<f32>>,
    /// Translation keys, pixels in the parent's frame.
    pub translate: Vec<Key<[f32; 2]>>,
    /// Scale keys along the bone's axes.
    pub scale: Vec<Key<[f32; 2]>>,
    /// Whether rotation takes the short way round between keys. Default `true`.
    pub shortest_rotation: bool,
}

impl Default for BoneTrack {
    fn default() -> Self {
        Self {
            rotate: Vec::new(),
            translate: Vec::new(),
            scale: Vec::new(),
            shortest_rotation: true,
        }
    }
}

/// A draw-order key: layer names from back to front, held until the next key.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawOrderKey {
    /// Seconds from the clip's start.
    pub time: f32,
    /// Layer names, back to front.
    pub order: Vec<String>,
}

/// A named animation clip.
#[derive(Debug, Clone, PartialEq)]
pub struct Clip {
    /// The clip's name.
    pub name: String,
    /// Length in seconds (> 0); sampling loops or clamps at it.
    pub duration: f32,
    /// Tracks by bone name.
    pub bones: BTreeMap<String, BoneTrack>,
    /// Draw-order keys (stepped).
    pub draw_order: Vec<DrawOrderKey>,
}

/// What sampling does with a time outside `0..duration`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Wrap {
    /// Wrap the time into the clip (`t mod duration`). The default.
    #[default]
    Loop,
    /// Hold the first or last pose.
    Clamp,
}

/// Why a clip is not valid.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum AnimationError {
    /// The clip JSON is malformed.
    Json(String),
    /// The name is empty.
    EmptyName,
    /// The duration is not a finite number above 0.
    BadDuration(f32),
    /// A key time is negative, not finite, or after the duration.
    BadTime {
        /// Where, e.g. `bones.arm.rotate[2]`.
        path: String,
        /// The time given.
        time: f32,
    },
    /// Keys are not in increasing time order.
    Unsorted {
        /// Where, e.g. `bones.arm.rotate[2]`.
        path: String,
    },
    /// A value or curve number is NaN or infinite, or a Bezier x is outside 0..=1.
    BadValue {
        /// Where, e.g. `bones.arm.rotate[2]`.
        path: String,
    },
    /// More keys than [`MAX_CLIP_KEYS`] ([`crate::limits::Limit::ClipKeys`]).
    Limit(crate::limits::LimitError),
}

impl fmt::Display for AnimationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AnimationError::Json(e) => write!(f, "malformed clip JSON: {e}"),
            AnimationError::EmptyName => write!(f, "clip name is empty"),
            AnimationError::BadDuration(d) => {
                write!(
                    f,
                    "clip duration must be a finite number of seconds above 0, got {d}"
                )
            }
            AnimationError::BadTime { path, time } => write!(
                f,
                "{path}: key time {time} is outside the clip (0 to its duration)"
            ),
            AnimationError::Unsorted { path } => {
                write!(f, "{path}: key is not later than the key before it")
            }
            AnimationError::BadValue { path } => write!(
                f,
                "{path}: value or curve is not finite (or a Bezier x is outside 0..1)"
            ),
            AnimationError::Limit(e) => write!(f, "clip too large: {e}"),
        }
    }
}

impl std::error::Error for AnimationError {}

trait Keyed: Copy {
    fn finite(&self) -> bool;
}
impl Keyed for f32 {
    fn finite(&self) -> bool {
        self.is_finite()
    }
}
impl Keyed for [f32; 2] {
    fn finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
}

fn check_times<'a>(
    path: &str,
    times: impl Iterator<Item = f32> + 'a,
    duration: f32,
) -> Result<(), AnimationError> {
    let mut previous = f32::NEG_INFINITY;
    for (i, time) in times.enumerate() {
        let at = || format!("{path}[{i}]");
        if !time.is_finite() || time < 0.0 || time > duration {
            return Err(AnimationError::BadTime { path: at(), time });
        }
        if time <= previous {
            return Err(AnimationError::Unsorted { path: at() });
        }
        previous = time;
    }
    Ok(())
}

fn check_keys<T: Keyed>(path: &str, keys: &[Key<T>], duration: f32) -> Result<(), AnimationError> {
    check_times(path, keys.iter().map(|k| k.time), duration)?;
    for (i, key) in keys.iter().enumerate() {
        let curve_ok = match key.interpolation {
            Interpolation::Bezier(c) => {
                c.iter().all(|v| v.is_finite())
                    && (0.0..=1.0).contains(&c[0])
                    && (0.0..=1.0).contains(&c[2])
            }
            _ => true,
        };
        if !key.value.finite() || !curve_ok {
            return Err(AnimationError::BadValue {
                path: format!("{path}[{i}]"),
            });
        }
    }
    Ok(())
}

/// Wraps degrees into (-180, 180].
fn short_angle(degrees: f32) -> f32 {
    let r = (degrees + 180.0).rem_euclid(360.0) - 180.0;
    if r <= -180.0 {
        r + 360.0
    } else {
        r
    }
}

/// The pair of keys around `t` and the eased fraction between them.
fn bracket<T: Copy>(keys: &[Key<T>], t: f32) -> Option<(T, T, f32)> {
    let first = keys.first()?;
    if t <= first.time {
        return Some((first.value, first.value, 0.0));
    }
    let next = keys.partition_point(|k| k.time <= t);
    let (Some(a), Some(b)) = (keys.get(next.wrapping_sub(1)), keys.get(next)) else {
        let last = keys.last()?;
        return Some((last.value, last.value, 0.0));
    };
    let u = (t - a.time) / (b.time - a.time);
    Some((a.value, b.value, a.interpolation.ease(u)))
}

fn lerp2(a: [f32; 2], b: [f32; 2], f: f32) -> [f32; 2] {
    [lerp(a[0], b[0], f, false), lerp(a[1], b[1], f, false)]
}

/// `a + (b - a) * f` (with the difference taken the short way round a circle of 360 when
/// `shortest`): exactly `a` at `f = 0`, so a stepped key holds its value; when `b - a`
/// overflows `f32` (keys near `±f32::MAX`), where it would give an infinity or, for a
/// stepped key, NaN, the short way comes from each angle's remainder and the long one from
/// `f64`. A result past the `f32` range (a Bezier ease overshooting far past its keys)
/// saturates at `±f32::MAX`: a sampled pose is always finite.
fn lerp(a: f32, b: f32, f: f32, shortest: bool) -> f32 {
    if f == 0.0 {
        return a;
    }
    let d = b - a;
    let d = if shortest {
        short_delta(a, b)
    } else if d.is_finite() {
        d
    } else {
        return saturate(f64::from(a) + (f64::from(b) - f64::from(a)) * f64::from(f));
    };
    let v = a + d * f;
    if v.is_finite() {
        v
    } else {
        saturate(f64::from(a) + f64::from(d) * f64::from(f))
    }
}

impl BoneTrack {
    /// The bone's transform at time `t` (seconds, already wrapped into the clip).
    #[must_use]
    pub fn sample(&self, t: f32) -> BoneTransform {
        let mut out = BoneTransform::IDENTITY;
        if let Some((a, b, f)) = bracket(&self.rotate, t) {
            out.rotate = lerp(a, b, f, self.shortest_rotation);
        }
        if let Some((a, b, f)) = bracket(&self.translate, t) {
            out.translate = lerp2(a, b, f);
        }
        if let Some((a, b, f)) = bracket(&self.scale, t) {
            out.scale = lerp2(a, b, f);
        }
        out
    }

    fn key_count(&self) -> usize {
        self.rotate.len() + self.translate.len() + self.scale.len()
    }
}

impl Clip {
    /// An empty clip of `duration` seconds.
    #[must_use]
    pub fn new(name: impl Into<String>, duration: f32) -> Self {
        Self {
            name: name.into(),
            duration,
            bones: BTreeMap::new(),
            draw_order: Vec::new(),
        }
    }

    /// Parses clip JSON and validates it.
    ///
    /// # Errors
    /// [`AnimationError::Json`] or any error of [`Clip::validate`].
    pub fn from_json(json: &str) -> Result<Self, AnimationError> {
        let clip: Clip = json::from_str(json).map_err(|e| AnimationError::Json(e.to_string()))?;
        clip.validate()?;
        Ok(clip)
    }

    /// The clip as JSON, in the form [`Clip::from_json`] reads (compact, deterministic).
    #[must_use]
    pub fn to_json(&self) -> String {
        json::to_string(self)
    }

    /// Checks the name, duration, key times (in `0..=duration`, strictly increasing per
    /// track), values and curves, and the key limit.
    ///
    /// # Errors
    /// The first problem found, with the path of the key.
    pub fn validate(&self) -> Result<(), AnimationError> {
        if self.name.is_empty() {
            return Err(AnimationError::EmptyName);
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(AnimationError::BadDuration(self.duration));
        }
        let keys: usize =
            self.bones.values().map(BoneTrack::key_count).sum::<usize>() + self.draw_order.len();
        crate::limits::check_count(crate::limits::Limit::ClipKeys, keys, MAX_CLIP_KEYS)
            .map_err(AnimationError::Limit)?;
        for (bone, track) in &self.bones {
            check_keys(
                &format!("bones.{bone}.rotate"),
                &track.rotate,
                self.duration,
            )?;
            check_keys(
                &format!("bones.{bone}.translate"),
                &track.translate,
                self.duration,
            )?;
            check_keys(&format!("bones.{bone}.scale"), &track.scale, self.duration)?;
        }
        check_times(
            "drawOrder",
            self.draw_order.iter().map(|k| k.time),
            self.duration,
        )
    }

    /// As [`Clip::wrap_time`], for a time in `f64` seconds (a clock such as JavaScript's
    /// `performance.now() / 1000`): looping takes the remainder in `f64` before narrowing,
    /// so a clip plays as smoothly after days as at 0. (`f32` seconds step by 8 ms after a
    /// day, and by 128 s at 1.7e9, today's Unix time.)
    #[must_use]
    pub fn wrap_time_f64(&self, t: f64, wrap: Wrap) -> f32 {
        let d = f64::from(self.duration);
        if !t.is_finite() || d.is_nan() || d <= 0.0 {
            return 0.0;
        }
        let t = match wrap {
            Wrap::Loop => t.rem_euclid(d),
            Wrap::Clamp => t.clamp(0.0, d),
        };
        // A remainder just below the duration may round up to it in `f32`: that is the
        // clip's start again when looping.
        let narrow = t as f32;
        match wrap {
            Wrap::Loop if narrow >= self.duration => 0.0,
            _ => narrow,
        }
    }

    /// Maps `t` seconds into the clip.
    #[must_use]
    pub fn wrap_time(&self, t: f32, wrap: Wrap) -> f32 {
        // Also for a NaN duration (`Clip::new` does not check; `validate` refuses it).
        if !t.is_finite() || self.duration.is_nan() || self.duration <= 0.0 {
            return 0.0;
        }
        match wrap {
            Wrap::Loop => t.rem_euclid(self.duration),
            Wrap::Clamp => t.clamp(0.0, self.duration),
        }
    }

    /// The pose at `t` seconds. Bones without a track are not in the pose (they stay at
    /// rest); a non-finite `t` samples time 0.
    #[must_use]
    pub fn sample(&self, t: f32, wrap: Wrap) -> Pose {
        let t = self.wrap_time(t, wrap);
        // Inserted one by one: collecting into a `BTreeMap` sorts first, with its own copy of
        // the standard library's sort (docs/SIZE.md).
        let mut bones = BTreeMap::new();
        for (name, track) in &self.bones {
            bones.insert(name.clone(), track.sample(t));
        }
        Pose { bones }
    }

    /// The draw order (layer names, back to front) at `t` seconds, if the clip keys one.
    #[must_use]
    pub fn draw_order_at(&self, t: f32, wrap: Wrap) -> Option<&[String]> {
        let t = self.wrap_time(t, wrap);
        let i = self.draw_order.partition_point(|k| k.time <= t);
        let key = self.draw_order.get(i.checked_sub(1)?)?;
        Some(&key.order)
    }
}

/// A draw-order key applied to layers drawn in the order `layers` (names, back to front):
/// the positions in `layers` of the new order, back to front. The layers `key` names take,
/// in the key's order, the places they hold in `layers`; layers it does not name (and
/// names no layer has) keep their places, and a name given twice counts once.
#[must_use]
pub(crate) fn keyed_order(layers: &[&str], key: &[String]) -> Vec<usize> {
    // The places the key's layers hold, found in order by one walk (no sort): the listed
    // layers fill them, in the key's order.
    let mut named = vec![false; layers.len()];
    let mut listed: Vec<usize> = Vec::new();
    for name in key {
        if let Some(i) = layers.iter().position(|l| l == name) {
            if let Some(seen) = named.get_mut(i).filter(|seen| !**seen) {
                *seen = true;
                listed.push(i);
            }
        }
    }
    let mut next = listed.into_iter();
    (0..layers.len())
        .map(|place| match named.get(place) {
            Some(true) => next.next().unwrap_or(place),
            _ => place,
        })
        .collect()
}

/// Crossfades two poses: `weight` 0 gives `a`, 1 gives `b`. Rotation blends the short way;
/// a bone missing from one pose counts as at rest there. `weight` is clamped to 0..=1.
#[must_use]
pub fn mix_poses(a: &Pose, b: &Pose, weight: f32) -> Pose {
    let w = if weight.is_nan() {
        0.0
    } else {
        weight.clamp(0.0, 1.0)
    };
    let mut bones = BTreeMap::new();
    for name in a.bones.keys().chain(b.bones.keys()) {
        if bones.contains_key(name) {
            continue;
        }
        let ta = a
            .bones
            .get(name)
            .copied()
            .unwrap_or(BoneTransform::IDENTITY);
        let tb = b
            .bones
            .get(name)
            .copied()
            .unwrap_or(BoneTransform::IDENTITY);
        let mixed = if w == 0.0 {
            ta
        } else if w == 1.0 {
            tb
        } else {
            BoneTransform {
                rotate: lerp(ta.rotate, tb.rotate, w, true),
                translate: lerp2(ta.translate, tb.translate, w),
                scale: lerp2(ta.scale, tb.scale, w),
            }
        };
        bones.insert(name.clone(), mixed);
    }
    Pose { bones }
}

/// JSON names of [`Interpolation`]'s variants, in order.
const INTERPOLATIONS: &[&str] = &["stepped", "linear", "bezier"];

/// `"stepped"`, `"linear"` or `{"bezier": [x1, y1, x2, y2]}`.
impl FromJson for Interpolation {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        if r.at_string() {
            return match r.variant("enum Interpolation", INTERPOLATIONS)? {
                0 => Ok(Interpolation::Stepped),
                1 => Ok(Interpolation::Linear),
                _ => Err(r.error("invalid type: unit variant, expected newtype variant")),
            };
        }
        let mut curve = None;
        r.object("enum Interpolation", |r, key| match key {
            "bezier" if curve.is_none() => r.field(&mut curve, key),
            "stepped" | "linear" => {
                Err(r.error("invalid type: newtype variant, expected unit variant"))
            }
            _ if curve.is_some() => Err(r.error("expected a single key for an enum")),
            _ => Err(r.unknown_variant(key, INTERPOLATIONS)),
        })?;
        Ok(Interpolation::Bezier(r.required(curve, "bezier")?))
    }
}

impl ToJson for Interpolation {
    fn to_json(&self, w: &mut Writer) {
        match self {
            Interpolation::Stepped => w.string("stepped"),
            Interpolation::Linear => w.string("linear"),
            Interpolation::Bezier(c) => w.object(|o| {
                o.field("bezier", c);
            }),
        }
    }
}

impl<T: FromJson> FromJson for Key<T> {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_fields!(r, "struct Key", {
            time: "time", value: "value", interpolation: "interpolation",
        });
        Ok(Self {
            time: r.required(time, "time")?,
            value: r.required(value, "value")?,
            interpolation: interpolation.unwrap_or_default(),
        })
    }
}

impl<T: ToJson> ToJson for Key<T> {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("time", &self.time)
                .field("value", &self.value)
                .field("interpolation", &self.interpolation);
        });
    }
}

impl FromJson for BoneTrack {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_fields!(r, "struct BoneTrack", {
            rotate: "rotate", translate: "translate", scale: "scale",
            shortest_rotation: "shortestRotation",
        });
        Ok(Self {
            rotate: rotate.unwrap_or_default(),
            translate: translate.unwrap_or_default(),
            scale: scale.unwrap_or_default(),
            shortest_rotation: shortest_rotation.unwrap_or(true),
        })
    }
}

impl ToJson for BoneTrack {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field_unless(self.rotate.is_empty(), "rotate", &self.rotate)
                .field_unless(self.translate.is_empty(), "translate", &self.translate)
                .field_unless(self.scale.is_empty(), "scale", &self.scale)
                .field_unless(
                    self.shortest_rotation,
                    "shortestRotation",
                    &self.shortest_rotation,
                );
        });
    }
}

impl FromJson for DrawOrderKey {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_fields!(r, "struct DrawOrderKey", { time: "time", order: "order" });
        Ok(Self {
            time: r.required(time, "time")?,
            order: r.required(order, "order")?,
        })
    }
}

impl ToJson for DrawOrderKey {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("time", &self.time).field("order", &self.order);
        });
    }
}

impl FromJson for Clip {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_fields!(r, "struct Clip", {
            name: "name", duration: "duration", bones: "bones", draw_order: "drawOrder",
        });
        Ok(Self {
            name: r.required(name, "name")?,
            duration: r.required(duration, "duration")?,
            bones: bones.unwrap_or_default(),
            draw_order: draw_order.unwrap_or_default(),
        })
    }
}

impl ToJson for Clip {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("name", &self.name)
                .field("duration", &self.duration)
                .field("bones", &self.bones)
                .field_unless(self.draw_order.is_empty(), "drawOrder", &self.draw_order);
        });
    }
}
