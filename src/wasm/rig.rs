//! The `Rig` class: the whole pipeline for JS. Bulk data crosses as typed arrays; small
//! structured input (skeleton, pose, clip, options) as plain objects or JSON strings, parsed
//! by the same code as the command line so the messages match. Every method validates
//! first; after a thrown error the object is unchanged and still usable.

// Without the `authoring` feature (the playback runtime) the authoring methods are not
// compiled, and the helpers and imports only they use are unused.
#![cfg_attr(not(feature = "authoring"), allow(unused_imports, dead_code))]

use super::{bytes, dimension, float32_out, js_error, mask_error, optional_string_arg, string_arg};
use crate::animation::{Clip, Wrap};
use crate::autobones::{SuggestError, SuggestOptions};
use crate::distance::Metric;
use crate::json::{self, read_fields, FromJson, JsonError, Reader};
use crate::limits::LimitError;
use crate::mesh::MeshOptions;
use crate::rig::{Rig as CoreRig, RigError};
use crate::skeleton::{Skeleton, SkeletonError};
use crate::skin::{IkOptions, Pose, SkinMode};
use crate::weights::WeightOptions;
use js_sys::{Float32Array, Uint16Array, Uint32Array};
use wasm_bindgen::prelude::*;

#[wasm_bindgen(typescript_custom_section)]
const TS_RIG_TYPES: &'static str = r#"
/** Meshing options; every field optional (defaults in parentheses). */
export interface MeshOptions {
  /** Alpha threshold 1..255 (128). */ threshold?: number;
  /** Outline tolerance in pixels, >= 0 (1). */ tolerance?: number;
  /** Minimum triangle angle in degrees, 0..34 (25). */ minAngle?: number;
  /** Largest triangle area in square pixels (none). */ maxArea?: number;
  /** Interior vertex spacing in pixels; sets maxArea (none). */ spacing?: number;
  /** Most vertices refinement may reach: its step budget, 1..1000000 (20000; over the maximum throws LIMIT). */ vertexBudget?: number;
  /** Islands smaller than this many pixels are dropped (16). */ minIslandArea?: number;
  /** Holes smaller than this many pixels are filled (16). */ minHoleArea?: number;
  /** Keep holes (true). */ keepHoles?: boolean;
  /** Minimum spacing between vertices in pixels (2). */ minVertexSpacing?: number;
}
/** Weighting options; every field optional (defaults in parentheses). */
export interface WeightOptions {
  /** Falloff in pixels for bones without their own smoothness, above 0 and at most 1000000 (16). */ smoothness?: number;
  /** Influences kept per vertex, 1..8 (4). */ influences?: number;
  /** Weights below this are dropped (0.0001). */ epsilon?: number;
  /** Distance metric ("chamfer"); "manhattan" is the reference, "straightLine" bleeds across gaps. */
  metric?: "chamfer" | "manhattan" | "straightLine";
  /** "geodesic" (exp of distance) or "smoothed" (diffused over the mesh) ("geodesic"). */
  mode?: "geodesic" | "smoothed";
  /** Diffusion strength of the smoothed mode (1; above 0, at most 1e6). */ smoothing?: number;
}
/** Skeleton JSON: `{bones: [{name, parent?, head: [x, y], tail: [x, y], smoothness?}]}`. */
export interface SkeletonJson { bones: { name: string; parent?: string; head: [number, number]; tail: [number, number]; smoothness?: number }[] }
/** Pose JSON: `{bones: {name: {rotate?, translate?: [x, y], scale?: [x, y]}}}`. */
export interface PoseJson { bones?: Record<string, { rotate?: number; translate?: [number, number]; scale?: [number, number] }> }
/** A layer's mesh: positions in image pixels, UVs in 0..1, counter-clockwise triangles. */
export interface RigMesh {
  positions: Float32Array;
  uvs: Float32Array;
  indices: Uint32Array;
  /** Boundary loops, each island's outer loop first, then its holes. */
  loops: { island: number; hole: boolean; vertices: number[] }[];
}
/** A layer's weights: `influences` entries per vertex. */
export interface RigWeights { influences: number; bones: Uint16Array; values: Float32Array; unreachable: Uint32Array }
/** An IK request: a chain of bone names from its root to its end, whose tail reaches for `target`. */
export interface IkRequest {
  /** Root first: each bone a descendant of the one before (its child, or further down; bones between that are not listed keep their rotation). Two bones where the second is the first's child use the analytic two-bone solver, other chains CCD. Any other list throws `BAD_ARGUMENT`. */ bones: string[];
  /** Image pixels. */ target: [number, number];
  /** 0..1 blend from the given pose to the solution (1). */ mix?: number;
  /** Two-bone chains: joint clockwise on screen of the root-target line (true). */ bendClockwise?: boolean;
  /** Two-bone chains: stretch to reach farther targets (false); it multiplies the parent's scale in the given pose, so solve from the pose before IK each frame, not from the last result. */ stretch?: boolean;
  /** Longer chains: most CCD passes (32, at most 10000). */ iterations?: number;
}
/** A weight-brush stroke in image pixels (see `paintWeights`). */
export interface BrushStroke {
  /** Bone whose weight is painted. */ bone: string;
  /** `set` (towards `value`), `add`, `subtract` or `smooth` (towards the neighbours' mean). */ op: "set" | "add" | "subtract" | "smooth";
  /** Target for `set`, 0..1 (default 1). */ value?: number;
  /** Brush centre, image pixels. */ x: number; y: number;
  /** Radius in pixels, > 0. */ radius: number;
  /** Strength at the centre, 0..1 (default 0.5). */ strength?: number;
  /** Falloff from centre to edge (default smooth). */ falloff?: "constant" | "linear" | "smooth";
  /** Bones whose weights stay as they are. */ locked?: string[];
}
/** A Spine export: skeleton JSON text, atlas text and the atlas page PNG. */
export interface SpineExport {
  json: string;
  atlas: string;
  png: Uint8Array;
  /** The atlas page's file name, as the atlas names it (the export name with `:`, control characters and `/ \ < > " | ? *` replaced, dots and white space trimmed, `_` before a Windows device name, then `.png`): write `png` under this name. */
  page: string;
}
/** Options of `suggestSkeleton`; every field optional (defaults in parentheses). */
export interface SuggestOptions {
  /** Approximate number of bones wanted, roots included, 1..1024 (none: bend angle and maxBoneLength decide). */ boneCount?: number;
  /** Leaf branches shorter than this many pixels are pruned (4). */ minBranchLength?: number;
  /** Leaf branches reaching less than this many junction radii past the junction are pruned (1). */ spurFactor?: number;
  /** A joint where a branch bends more than this many degrees, 0..180 (30). */ bendAngle?: number;
  /** Longest bone in pixels, >= 1 (a fifth of the island's bounding-box diagonal); a branch's last bone is stretched to about a pixel from the outline, up to its width further. */ maxBoneLength?: number;
  /** Islands with fewer opaque pixels get no bones, whole number (the rig's mesh option `minIslandArea`, itself 16 by default, so islands the mesh dropped get no bones). */ minIslandArea?: number;
}
/** A distance field in image pixels; Infinity where the bone cannot reach. */
export interface DistanceFieldData { width: number; height: number; values: Float32Array }
"#;

fn rig_error(e: &RigError) -> JsValue {
    let code = match e {
        RigError::Image(m) => return mask_error(m),
        RigError::Mesh(crate::mesh::MeshError::Limit(_)) => "LIMIT",
        RigError::Weights(crate::weights::WeightError::Limit(_)) => "LIMIT",
        RigError::Mesh(_) | RigError::Weights(_) => "BAD_OPTION",
        RigError::Skeleton(SkeletonError::Limit(_)) => "LIMIT",
        RigError::Skeleton(_) => "BAD_SKELETON",
        RigError::Pose(_) => "BAD_POSE",
        // A rig's influences were checked when set: a matrix that is not finite comes from
        // the pose (finite numbers whose product overflows).
        RigError::Skin(crate::skin::SkinError::NonFiniteMatrix { .. }) => "BAD_POSE",
        RigError::Skin(_) => "BAD_ARGUMENT",
        RigError::Document(crate::document::DocumentError::Limit(LimitError { .. })) => "LIMIT",
        RigError::Document(_) => "BAD_DOCUMENT",
        RigError::Render(crate::render::RenderError::Limit(_)) => "LIMIT",
        RigError::Render(_) => "BAD_ARGUMENT",
        RigError::Ik(crate::skin::IkError::Pose(_)) => "BAD_POSE",
        RigError::Ik(_) => "BAD_ARGUMENT",
        RigError::NotFound(_) => "NOT_FOUND",
        RigError::Invalid(_) => "BAD_ARGUMENT",
        RigError::Suggest(SuggestError::NoIsland { .. }) => "BAD_IMAGE",
        RigError::Suggest(SuggestError::Skeleton(SkeletonError::Limit(_))) => "LIMIT",
        RigError::Suggest(SuggestError::BadOption {
            option,
            value,
            expected,
        }) => {
            // The message names the option as `suggestSkeleton` takes it, not the field.
            let name = match *option {
                "bone_count" => "boneCount",
                "min_branch_length" => "minBranchLength",
                "spur_factor" => "spurFactor",
                "bend_angle_deg" => "bendAngle",
                "max_bone_length" => "maxBoneLength",
                other => other,
            };
            return js_error(
                "BAD_ARGUMENT",
                &format!("option {name} must be {expected}, got {value}"),
            );
        }
        RigError::Suggest(_) => "BAD_ARGUMENT",
    };
    js_error(code, &e.to_string())
}

fn export_options(name: Option<String>) -> crate::export::ExportOptions {
    let options = crate::export::ExportOptions::default();
    match name {
        Some(n) if !n.is_empty() => options.with_name(n),
        _ => options,
    }
}

fn export_error(e: &crate::export::ExportError) -> JsValue {
    use crate::export::ExportError;
    let code = match e {
        ExportError::Document(crate::document::DocumentError::Limit(_))
        | ExportError::TooLarge(_)
        | ExportError::RotationTooLarge { .. }
        | ExportError::TooManyKeys { .. } => "LIMIT",
        ExportError::Image(_) => "BAD_IMAGE",
        _ => "BAD_DOCUMENT",
    };
    js_error(code, &e.to_string())
}

/// JSON text of a value given as a string or as a plain object.
fn json_text(name: &str, value: &JsValue) -> Result<String, JsValue> {
    if let Some(s) = value.as_string() {
        return Ok(s);
    }
    if !value.is_object() {
        return Err(js_error(
            "BAD_ARGUMENT",
            &format!("{name} must be an object or a JSON string"),
        ));
    }
    // JSON.stringify writes NaN and ±Infinity as null, which an optional field reads as
    // absent: `{threshold: NaN}` meshed with the default threshold. The replacer refuses the
    // first such number; it runs no user code and touches no rig. The package's entries
    // register one written in JS (`super::set_json_replacer`), so no call crosses into wasm
    // per value (`skin` with an 8-bone pose object, t-rex: 30 us a call with a Rust closure
    // as the replacer, 20-23 us with the JS one, 13.5 us with the pose as text); the raw
    // bindings fall back to a Rust closure.
    let bad: std::rc::Rc<std::cell::RefCell<Option<(String, f64)>>> = Default::default();
    let text = match super::JSON_REPLACER.with(|r| r.borrow().clone()) {
        Some(replacer) => js_sys::JSON::stringify_with_replacer(value, &replacer),
        None => {
            let seen = std::rc::Rc::clone(&bad);
            let replacer = wasm_bindgen::closure::Closure::<
                dyn FnMut(JsValue, JsValue) -> Result<JsValue, JsValue>,
            >::new(move |key: JsValue, v: JsValue| {
                match v.as_f64() {
                    Some(n) if !n.is_finite() => {
                        if let Ok(mut first) = seen.try_borrow_mut() {
                            *first = Some((key.as_string().unwrap_or_default(), n));
                        }
                        Err(JsValue::NULL) // stops JSON.stringify at the first
                    }
                    _ => Ok(v),
                }
            });
            let text = js_sys::JSON::stringify_with_replacer(value, replacer.as_ref());
            drop(replacer);
            text
        }
    };
    let text = match text {
        Ok(s) => s.as_string(),
        Err(e) => {
            // What the JS replacer throws: `{ nonFiniteKey, nonFiniteValue }`.
            let key = js_sys::Reflect::get(&e, &"nonFiniteKey".into()).ok();
            let number = js_sys::Reflect::get(&e, &"nonFiniteValue".into()).ok();
            if let (Some(key), Some(n)) = (
                key.and_then(|k| k.as_string()),
                number.and_then(|n| n.as_f64()),
            ) {
                *bad.borrow_mut() = Some((key, n));
            } else if js_sys::Reflect::get(&e, &"code".into()).is_ok_and(|c| c.is_string()) {
                // A coded error thrown from the value's `toJSON` or a getter (this package's
                // own, e.g. a call back into this rig) is passed on as it is.
                return Err(e);
            }
            None
        }
    };
    if let Some((key, n)) = bad.borrow().as_ref() {
        let code = match name {
            "pose" => "BAD_POSE",
            "skeleton" => "BAD_SKELETON",
            "document" | "clip" => "BAD_DOCUMENT",
            "stroke" | "meshOptions" | "weightOptions" => "BAD_OPTION",
            _ => "BAD_ARGUMENT",
        };
        let n = if n.is_nan() {
            "NaN"
        } else if *n > 0.0 {
            "Infinity"
        } else {
            "-Infinity"
        };
        let at = if key.is_empty() {
            String::new()
        } else {
            format!(" at `{key}`")
        };
        return Err(js_error(
            code,
            &format!("{name} has {n}{at}: numbers must be finite"),
        ));
    }
    text.ok_or_else(|| js_error("BAD_ARGUMENT", &format!("{name} cannot be written as JSON")))
}

fn options<T: FromJson + Default>(name: &str, value: &JsValue) -> Result<T, JsValue> {
    if value.is_undefined() || value.is_null() {
        return Ok(T::default());
    }
    let text = json_text(name, value)?;
    json::from_str(&text).map_err(|e| js_error("BAD_OPTION", &format!("bad {name}: {e}")))
}

struct JsIkRequest {
    bones: Vec<String>,
    target: [f32; 2],
    mix: Option<f32>,
    bend_clockwise: Option<bool>,
    stretch: Option<bool>,
    iterations: Option<u32>,
}

struct JsBrushStroke {
    bone: String,
    op: JsBrushOp,
    value: Option<f32>,
    x: f32,
    y: f32,
    radius: f32,
    strength: Option<f32>,
    falloff: Option<JsFalloff>,
    locked: Vec<String>,
}

impl FromJson for JsIkRequest {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_fields!(r, "struct JsIkRequest", {
            bones: "bones", target: "target", mix: "mix", bend_clockwise: "bendClockwise",
            stretch: "stretch", iterations: "iterations",
        });
        Ok(Self {
            bones: r.required(bones, "bones")?,
            target: r.required(target, "target")?,
            mix: mix.flatten(),
            bend_clockwise: bend_clockwise.flatten(),
            stretch: stretch.flatten(),
            iterations: iterations.flatten(),
        })
    }
}

impl FromJson for JsBrushStroke {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_fields!(r, "struct JsBrushStroke", {
            bone: "bone", op: "op", value: "value", x: "x", y: "y", radius: "radius",
            strength: "strength", falloff: "falloff", locked: "locked",
        });
        Ok(Self {
            bone: r.required(bone, "bone")?,
            op: r.required(op, "op")?,
            value: value.flatten(),
            x: r.required(x, "x")?,
            y: r.required(y, "y")?,
            radius: r.required(radius, "radius")?,
            strength: strength.flatten(),
            falloff: falloff.flatten(),
            locked: locked.unwrap_or_default(),
        })
    }
}

/// A unit-variant enum read from its camelCase name: `$name` lists the variants in the
/// order of `$names`.
macro_rules! js_enum {
    ($ty:ident, $what:literal, [$($variant:ident = $name:literal),*]) => {
        impl FromJson for $ty {
            fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
                const VARIANTS: &[$ty] = &[$($ty::$variant),*];
                let i = r.variant($what, &[$($name),*])?;
                VARIANTS.get(i).copied().ok_or_else(|| r.error("unknown variant"))
            }
        }
    };
}

js_enum!(
    JsBrushOp,
    "enum JsBrushOp",
    [
        Set = "set",
        Add = "add",
        Subtract = "subtract",
        Smooth = "smooth"
    ]
);
js_enum!(
    JsFalloff,
    "enum JsFalloff",
    [Constant = "constant", Linear = "linear", Smooth = "smooth"]
);

#[derive(Clone, Copy)]
enum JsBrushOp {
    Set,
    Add,
    Subtract,
    Smooth,
}

#[derive(Clone, Copy)]
enum JsFalloff {
    Constant,
    Linear,
    Smooth,
}

/// Reads `suggestSkeleton`'s options object field by field, so `NaN`, negative numbers,
/// wrong types and unknown names are refused (`BAD_ARGUMENT`) instead of being lost in JSON.
fn suggest_options(value: &JsValue, defaults: SuggestOptions) -> Result<SuggestOptions, JsValue> {
    let mut o = defaults;
    if value.is_undefined() || value.is_null() {
        return Ok(o);
    }
    let bad = |message: String| js_error("BAD_ARGUMENT", &message);
    if !value.is_object() || super::is_array("suggestSkeleton options", value)? {
        return Err(bad("suggestSkeleton options must be an object".into()));
    }
    // Only calls that catch what a proxy or a getter throws: an exception that escaped
    // through this method would leave the rig borrowed, and every later call would fail.
    let object: &js_sys::Object = value.unchecked_ref();
    for key in js_sys::Reflect::own_keys(object)?.iter() {
        let Some(name) = key.as_string() else {
            continue; // a symbol key
        };
        let field = js_sys::Reflect::get(value, &key)?;
        if field.is_undefined() {
            continue;
        }
        let n = field
            .as_f64()
            .ok_or_else(|| bad(format!("option {name} must be a number")))?;
        if !n.is_finite() || n < 0.0 {
            return Err(bad(format!(
                "option {name} must be a finite number >= 0, got {}",
                super::js_number(n)
            )));
        }
        o = match name.as_str() {
            "boneCount" => {
                let n = super::whole_number("option boneCount", n, 1.0, crate::limits::MAX_BONES as f64)?;
                o.with_bone_count(n as usize)
            }
            "minBranchLength" => o.with_min_branch_length(n as f32),
            "spurFactor" => o.with_spur_factor(n as f32),
            "bendAngle" => o.with_bend_angle_deg(n as f32),
            "maxBoneLength" => o.with_max_bone_length(n as f32),
            "minIslandArea" => {
                let n = super::whole_number("option minIslandArea", n, 0.0, 9.0e15)?;
                o.with_min_island_area(n as u64)
            }
            _ => {
                return Err(bad(format!(
                    "unknown option {name} (options: boneCount, minBranchLength, spurFactor, bendAngle, maxBoneLength, minIslandArea)"
                )))
            }
        };
    }
    Ok(o)
}

/// A sprite rig: mesh, skeleton, weights, clips; posed and skinned per frame.
#[wasm_bindgen]
pub struct Rig {
    core: CoreRig,
}

/// `distanceField`'s metric name; none is chamfer.
fn metric_argument(name: Option<&str>) -> Result<Metric, JsValue> {
    match name {
        None | Some("chamfer") => Ok(Metric::Chamfer),
        Some("manhattan") => Ok(Metric::Manhattan),
        Some("straightLine") => Ok(Metric::StraightLine),
        Some(other) => Err(js_error(
            "BAD_ARGUMENT",
            &format!("unknown metric \"{other}\" (metrics: chamfer, manhattan, straightLine)"),
        )),
    }
}

/// A layer index argument (absent: layer 0). Numbers and booleans reach the bindings as
/// `JsValue`s, read without coercion: wasm-bindgen's glue converts a `f64` or `bool`
/// parameter after it has read the object's pointer, and an object's `valueOf` that frees
/// the rig ran in between, so the call went on with freed memory (another rig's, once
/// reused). An object, a string or a boolean where a number goes is `BAD_ARGUMENT`.
fn layer_index(layer: &JsValue) -> Result<usize, JsValue> {
    let n = super::number_arg("layer", layer)?.unwrap_or(0.0);
    Ok(super::whole_number("layer", n, 0.0, f64::from(u32::MAX))? as usize)
}

/// An optional `out` argument; what it is gets checked where it is used
/// ([`super::float32_out`]).
fn optional_out(out: JsValue) -> Option<Float32Array> {
    (!(out.is_undefined() || out.is_null())).then(|| out.unchecked_into())
}

/// A layer index that must be given.
fn required_layer(layer: &JsValue) -> Result<usize, JsValue> {
    if layer.is_undefined() || layer.is_null() {
        return Err(js_error("BAD_ARGUMENT", "layer must be a whole number"));
    }
    layer_index(layer)
}

/// A clip time in seconds: a finite number within the `f32` range (kept in `f64`, which
/// [`Clip::wrap_time_f64`](crate::animation::Clip::wrap_time_f64) narrows after looping).
fn clip_time(time: &JsValue) -> Result<f64, JsValue> {
    match super::number_arg("time", time)? {
        Some(t) if t.is_finite() && t.abs() <= f64::from(f32::MAX) => Ok(t),
        Some(t) => Err(js_error(
            "BAD_ARGUMENT",
            &format!(
                "time must be a finite number of seconds, got {}",
                super::js_number(t)
            ),
        )),
        None => Err(js_error("BAD_ARGUMENT", "time must be a number of seconds")),
    }
}

/// The optional `loop` argument of the clip methods: `true` (the default) loops, `false`
/// holds the first and last poses. Anything but a boolean, `undefined` or `null` is refused.
fn clip_wrap(value: &JsValue) -> Result<Wrap, JsValue> {
    if value.is_undefined() || value.is_null() {
        return Ok(Wrap::Loop);
    }
    match value.as_bool() {
        Some(true) => Ok(Wrap::Loop),
        Some(false) => Ok(Wrap::Clamp),
        None => Err(js_error("BAD_ARGUMENT", "loop must be true or false")),
    }
}

#[wasm_bindgen]
impl Rig {
    /// Meshes straight-alpha RGBA8 pixels (`Uint8Array`, or `ImageData.data`) of
    /// `width x height` into a one-layer rig.
    ///
    /// Throws `BAD_ARGUMENT`, `BAD_IMAGE`, `BAD_OPTION` or `LIMIT`.
    #[cfg(feature = "authoring")]
    #[wasm_bindgen(js_name = fromRgba)]
    pub fn from_rgba(
        #[wasm_bindgen(unchecked_param_type = "Uint8Array | Uint8ClampedArray")] rgba: &JsValue,
        #[wasm_bindgen(unchecked_param_type = "number")] width: &JsValue,
        #[wasm_bindgen(unchecked_param_type = "number")] height: &JsValue,
        #[wasm_bindgen(js_name = meshOptions, unchecked_optional_param_type = "MeshOptions")]
        mesh_options: &JsValue,
    ) -> Result<Rig, JsValue> {
        let (width, height) = (dimension("width", width)?, dimension("height", height)?);
        let opts = options::<MeshOptions>("meshOptions", mesh_options)?;
        let rgba = bytes("rgba", rgba)?;
        let core = CoreRig::from_rgba(width, height, rgba, &opts).map_err(|e| rig_error(&e))?;
        Ok(Rig { core })
    }

    /// Meshes PNG bytes into a one-layer rig; the PNG is embedded in the rig document.
    ///
    /// Throws `BAD_ARGUMENT`, `BAD_IMAGE`, `BAD_OPTION` or `LIMIT`.
    #[cfg(feature = "authoring")]
    #[wasm_bindgen(js_name = fromPng)]
    pub fn from_png(
        #[wasm_bindgen(unchecked_param_type = "Uint8Array")] png: &JsValue,
        #[wasm_bindgen(js_name = meshOptions, unchecked_optional_param_type = "MeshOptions")]
        mesh_options: &JsValue,
    ) -> Result<Rig, JsValue> {
        let opts = options::<MeshOptions>("meshOptions", mesh_options)?;
        let png = bytes("png", png)?;
        let core = CoreRig::from_png(&png, &opts).map_err(|e| rig_error(&e))?;
        Ok(Rig { core })
    }

    /// Loads a rig document (an object or its JSON text), validating all of it.
    ///
    /// Throws `BAD_DOCUMENT` (the message names the JSON path), `LIMIT`, or `BAD_ARGUMENT`
    /// for something that is neither an object nor a string.
    #[wasm_bindgen(js_name = fromJSON)]
    pub fn from_json(
        #[wasm_bindgen(unchecked_param_type = "object | string")] document: &JsValue,
    ) -> Result<Rig, JsValue> {
        let text = json_text("document", document)?;
        let core = CoreRig::from_json(&text).map_err(|e| rig_error(&e))?;
        Ok(Rig { core })
    }

    /// The rig document's JSON text; save, load, save gives the same bytes.
    pub fn save(&self) -> Result<String, JsValue> {
        self.core.to_json().map_err(|e| rig_error(&e))
    }

    /// The rig document as a plain object (so `JSON.stringify(rig)` writes the document).
    #[wasm_bindgen(js_name = toJSON, unchecked_return_type = "object")]
    pub fn to_json(&self) -> Result<JsValue, JsValue> {
        let text = self.save()?;
        js_sys::JSON::parse(&text)
    }

    /// Canvas width in pixels.
    #[wasm_bindgen(getter)]
    #[must_use]
    pub fn width(&self) -> u32 {
        self.core.document().width
    }

    /// Canvas height in pixels.
    #[wasm_bindgen(getter)]
    #[must_use]
    pub fn height(&self) -> u32 {
        self.core.document().height
    }

    /// Number of layers.
    #[wasm_bindgen(getter, js_name = layerCount)]
    #[must_use]
    pub fn layer_count(&self) -> usize {
        self.core.document().layers.len()
    }

    /// Re-meshes every layer; weights are dropped and must be computed again. `meshOptions`
    /// are the options to use, as `fromPng` takes them: a field not given takes its
    /// default, not the rig's current value. Without `meshOptions` (or `null`) the rig's
    /// current options are used (those of its last meshing, or of the document it was
    /// loaded from: `meshOptions` of `save()`'s `options.mesh`). A rig with layers split
    /// into islands keeps the threshold they were split at: options without `threshold`
    /// take it.
    ///
    /// Throws `BAD_OPTION` or `LIMIT`, `BAD_ARGUMENT` for another threshold on a rig with
    /// split layers, `NOT_FOUND` when a layer has no pixels (an image given only by `uri`,
    /// which `computeWeights` refuses too); the rig is then unchanged.
    #[cfg(feature = "authoring")]
    pub fn remesh(
        &mut self,
        #[wasm_bindgen(js_name = meshOptions, unchecked_optional_param_type = "MeshOptions | null")]
        mesh_options: &JsValue,
    ) -> Result<(), JsValue> {
        let opts = if mesh_options.is_undefined() || mesh_options.is_null() {
            self.core.mesh_options().clone()
        } else {
            options::<MeshOptions>("meshOptions", mesh_options)?
        };
        self.core.remesh(&opts).map_err(|e| rig_error(&e))
    }

    /// Sets the skeleton (skeleton JSON, as an object or text); weights are dropped, unless
    /// only bones' parents changed (same bones in the same order, same ends and smoothness:
    /// weights do not depend on the hierarchy, so a reparent keeps them, painted ones too).
    ///
    /// Throws `BAD_SKELETON`, `LIMIT` or `BAD_ARGUMENT` (a clip animates a removed bone).
    #[wasm_bindgen(js_name = setSkeleton)]
    pub fn set_skeleton(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "SkeletonJson | string")] skeleton: &JsValue,
    ) -> Result<(), JsValue> {
        let text = json_text("skeleton", skeleton)?;
        let skeleton = Skeleton::from_json(&text).map_err(|e| rig_error(&RigError::Skeleton(e)))?;
        self.core.set_skeleton(skeleton).map_err(|e| rig_error(&e))
    }

    /// The skeleton as skeleton JSON.
    #[wasm_bindgen(unchecked_return_type = "SkeletonJson")]
    pub fn skeleton(&self) -> Result<JsValue, JsValue> {
        js_sys::JSON::parse(&self.core.skeleton().to_json())
    }

    /// A skeleton suggested from the first layer's shape, as skeleton JSON (the rig is
    /// not changed; pass it to `setSkeleton`). Bones are named `root`, `branchK.J`, and
    /// `islandN.`-prefixed for further islands.
    ///
    /// Throws `BAD_ARGUMENT` (bad options: wrong type, NaN, negative, out of range, unknown
    /// name), `BAD_IMAGE` (no island large enough), `LIMIT` or `NOT_FOUND`.
    #[cfg(feature = "authoring")]
    #[wasm_bindgen(js_name = suggestSkeleton, unchecked_return_type = "SkeletonJson")]
    pub fn suggest_skeleton(
        &self,
        #[wasm_bindgen(unchecked_optional_param_type = "SuggestOptions")] options: &JsValue,
    ) -> Result<JsValue, JsValue> {
        // Islands the mesh dropped get no bones unless the options say otherwise.
        let defaults = SuggestOptions::default()
            .with_min_island_area(self.core.mesh_options().min_island_area);
        let opts = suggest_options(options, defaults)?;
        let skeleton = self
            .core
            .suggest_skeleton(&opts)
            .map_err(|e| rig_error(&e))?;
        js_sys::JSON::parse(&skeleton.to_json())
    }

    /// Computes every layer's weights by geodesic distance; the bones in `lockedBones`
    /// keep their current weights and the others share the rest.
    ///
    /// Throws `BAD_OPTION` (bad options, no bones, or weights with another number of
    /// influences than a lock can keep), `NOT_FOUND` (a layer whose image has no pixels
    /// here, such as an image given by `uri` only); the rig is then unchanged.
    #[cfg(feature = "authoring")]
    #[wasm_bindgen(js_name = computeWeights)]
    pub fn compute_weights(
        &mut self,
        #[wasm_bindgen(js_name = weightOptions, unchecked_optional_param_type = "WeightOptions")]
        weight_options: &JsValue,
    ) -> Result<(), JsValue> {
        let opts = options::<WeightOptions>("weightOptions", weight_options)?;
        self.core.compute_weights(&opts).map_err(|e| rig_error(&e))
    }

    /// Computes the weights of the layers listed in `layers` (indices) only, as
    /// `computeWeights` does for all: every other layer keeps its weights, painted ones
    /// included, and its `unreachable` list. Locked bones keep their weights in the listed
    /// layers. For a layer whose bones changed, or a layer just added, while the others
    /// hold painted weights. A layer listed twice is weighted once; `[]` changes nothing.
    ///
    /// Throws `BAD_ARGUMENT` (anything but an array of whole numbers), `NOT_FOUND` (an index
    /// past the last layer), and what `computeWeights` throws; the rig is then unchanged.
    #[cfg(feature = "authoring")]
    #[wasm_bindgen(js_name = computeLayerWeights)]
    pub fn compute_layer_weights(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "number[]")] layers: &JsValue,
        #[wasm_bindgen(js_name = weightOptions, unchecked_optional_param_type = "WeightOptions")]
        weight_options: &JsValue,
    ) -> Result<(), JsValue> {
        let not_a_list = |detail: &str| {
            js_error(
                "BAD_ARGUMENT",
                &format!("layers must be an array of layer indices{detail}"),
            )
        };
        if !super::is_array("layers", layers)? {
            return Err(not_a_list(""));
        }
        let list: Vec<usize> = json::from_str(&json_text("layers", layers)?)
            .map_err(|e| not_a_list(&format!(": {e}")))?;
        let opts = options::<WeightOptions>("weightOptions", weight_options)?;
        self.core
            .compute_layer_weights(&list, &opts)
            .map_err(|e| rig_error(&e))
    }

    /// The bones whose weights `computeWeights` and `moveBone` keep (painted ones included),
    /// the others sharing the rest. Editing state: not saved in the document.
    #[wasm_bindgen(getter, js_name = lockedBones)]
    pub fn locked_bones(&self) -> Vec<String> {
        self.core.locked_bones().to_vec()
    }

    /// Locks the weights of these bones (`[]` unlocks all).
    ///
    /// Throws `NOT_FOUND` for an unknown bone, `BAD_ARGUMENT` for anything but an array of
    /// names; the locks are then unchanged.
    #[cfg(feature = "authoring")]
    #[wasm_bindgen(setter, js_name = lockedBones)]
    pub fn set_locked_bones(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "string[]")] names: &JsValue,
    ) -> Result<(), JsValue> {
        let names: Vec<String> =
            json::from_str(&json_text("lockedBones", names)?).map_err(|e| {
                js_error(
                    "BAD_ARGUMENT",
                    &format!("lockedBones must be an array of bone names: {e}"),
                )
            })?;
        self.core.set_locked_bones(names).map_err(|e| rig_error(&e))
    }

    /// Paints a layer's (default 0) weights with a brush stroke: set, add, subtract or
    /// smooth one bone's weight around a point, every vertex's sum kept at 1, locked bones
    /// untouched. Returns how many vertices changed.
    ///
    /// Throws `BAD_ARGUMENT` (a stroke that is not a `BrushStroke`, a bone that is in
    /// `locked` or that the layer's bones do not allow), `BAD_OPTION` (radius, strength or
    /// value out of range), `NOT_FOUND` (bone, layer, or no weights yet); the rig is then
    /// unchanged.
    #[cfg(feature = "authoring")]
    #[wasm_bindgen(js_name = paintWeights)]
    pub fn paint_weights(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "BrushStroke")] stroke: &JsValue,
        #[wasm_bindgen(unchecked_optional_param_type = "number | null")] layer: JsValue,
    ) -> Result<usize, JsValue> {
        let layer = layer_index(&layer)?;
        if stroke.is_undefined() || stroke.is_null() {
            return Err(js_error(
                "BAD_ARGUMENT",
                "paintWeights needs a brush stroke",
            ));
        }
        let text = json_text("stroke", stroke)?;
        let s: JsBrushStroke = json::from_str(&text)
            .map_err(|e| js_error("BAD_ARGUMENT", &format!("bad brush stroke: {e}")))?;
        let op = match s.op {
            JsBrushOp::Set => crate::weights::BrushOp::Set(s.value.unwrap_or(1.0)),
            JsBrushOp::Add => crate::weights::BrushOp::Add,
            JsBrushOp::Subtract => crate::weights::BrushOp::Subtract,
            JsBrushOp::Smooth => crate::weights::BrushOp::Smooth,
        };
        let brush = crate::weights::Brush {
            centre: glam::Vec2::new(s.x, s.y),
            radius: s.radius,
            strength: s.strength.unwrap_or(0.5),
            falloff: match s.falloff {
                Some(JsFalloff::Constant) => crate::weights::Falloff::Constant,
                Some(JsFalloff::Linear) => crate::weights::Falloff::Linear,
                Some(JsFalloff::Smooth) | None => crate::weights::Falloff::Smooth,
            },
        };
        self.core
            .paint_weights(layer, &s.bone, op, &brush, &s.locked)
            .map_err(|e| rig_error(&e))
    }

    /// Moves bone `name` to `head`-`tail` (`[x, y]` image pixels) and re-weights: right
    /// after `computeWeights` (geodesic, one smoothness) only what the bone changes is
    /// recomputed, so this can follow a drag; otherwise a full weighting. Same result.
    ///
    /// Throws `NOT_FOUND` (bone, or a layer whose image has no pixels here), `BAD_SKELETON`
    /// (non-finite points), `BAD_ARGUMENT` (not two numbers each), `BAD_OPTION` (a layer
    /// whose list of allowed bones is empty); the rig is then unchanged.
    #[cfg(feature = "authoring")]
    #[wasm_bindgen(js_name = moveBone)]
    pub fn move_bone(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "string")] name: JsValue,
        #[wasm_bindgen(unchecked_param_type = "[number, number]")] head: &JsValue,
        #[wasm_bindgen(unchecked_param_type = "[number, number]")] tail: &JsValue,
    ) -> Result<(), JsValue> {
        let point = |what: &str, v: &JsValue| -> Result<glam::Vec2, JsValue> {
            point(v)
                .map(glam::Vec2::from)
                .ok_or_else(|| js_error("BAD_ARGUMENT", &format!("{what} must be [x, y]")))
        };
        let name = string_arg("name", &name)?;
        let (head, tail) = (point("head", head)?, point("tail", tail)?);
        self.core
            .move_bone(&name, head, tail)
            .map_err(|e| rig_error(&e))
    }

    /// A layer's mesh (default layer 0) as typed arrays (copies).
    ///
    /// Throws `NOT_FOUND` for a layer the rig does not have, `BAD_ARGUMENT` for a layer that
    /// is not a whole number.
    #[wasm_bindgen(unchecked_return_type = "RigMesh")]
    pub fn mesh(
        &self,
        #[wasm_bindgen(unchecked_optional_param_type = "number | null")] layer: JsValue,
    ) -> Result<JsValue, JsValue> {
        let i = layer_index(&layer)?;
        let l = self.layer(i)?;
        let out = js_sys::Object::new();
        set(
            &out,
            "positions",
            &Float32Array::from(l.mesh.vertices.as_slice()),
        )?;
        set(&out, "uvs", &Float32Array::from(l.mesh.uvs.as_slice()))?;
        set(
            &out,
            "indices",
            &Uint32Array::from(l.mesh.triangles.as_slice()),
        )?;
        let loops = js_sys::JSON::parse(&json::to_string(&l.mesh.loops))?;
        set(&out, "loops", &loops)?;
        Ok(out.into())
    }

    /// A layer's weights (default layer 0), or `null` before `computeWeights`. `unreachable`
    /// lists the vertices no bone reached at this rig's last weighting: documents do not
    /// store it, so it is empty on a rig loaded from one until it is weighted again.
    ///
    /// Throws as `mesh`.
    #[wasm_bindgen(unchecked_return_type = "RigWeights | null")]
    pub fn weights(
        &self,
        #[wasm_bindgen(unchecked_optional_param_type = "number | null")] layer: JsValue,
    ) -> Result<JsValue, JsValue> {
        let i = layer_index(&layer)?;
        let Some(w) = &self.layer(i)?.weights else {
            return Ok(JsValue::NULL);
        };
        let out = js_sys::Object::new();
        set(&out, "influences", &JsValue::from(w.influences))?;
        set(&out, "bones", &Uint16Array::from(w.bones.as_slice()))?;
        set(&out, "values", &Float32Array::from(w.values.as_slice()))?;
        set(
            &out,
            "unreachable",
            &Uint32Array::from(self.core.unreachable_vertices(i)),
        )?;
        Ok(out.into())
    }

    /// The quality report of a layer's meshing (default layer 0), or `null` for a layer
    /// whose document has none.
    ///
    /// Throws as `mesh`.
    #[wasm_bindgen(unchecked_return_type = "object | null")]
    pub fn quality(
        &self,
        #[wasm_bindgen(unchecked_optional_param_type = "number | null")] layer: JsValue,
    ) -> Result<JsValue, JsValue> {
        let i = layer_index(&layer)?;
        self.layer(i)?;
        match self.core.quality(i) {
            Some(q) => js_sys::JSON::parse(&json::to_string(q)),
            None => Ok(JsValue::NULL),
        }
    }

    /// The geodesic distance field of bone `name` over a layer's mask (default layer 0), by
    /// `metric` (default `"chamfer"`; `"manhattan"` is the 4-neighbour reference pass,
    /// `"straightLine"` ignores the shape).
    ///
    /// Throws `NOT_FOUND` for an unknown bone or layer, `BAD_ARGUMENT` for an unknown metric.
    #[cfg(feature = "authoring")]
    #[wasm_bindgen(js_name = distanceField, unchecked_return_type = "DistanceFieldData")]
    pub fn distance_field(
        &self,
        #[wasm_bindgen(unchecked_param_type = "string")] name: JsValue,
        #[wasm_bindgen(unchecked_optional_param_type = "number | null")] layer: JsValue,
        #[wasm_bindgen(unchecked_optional_param_type = "string | null")] metric: Option<JsValue>,
    ) -> Result<JsValue, JsValue> {
        let name = string_arg("name", &name)?;
        let metric = metric.unwrap_or(JsValue::UNDEFINED);
        let metric = metric_argument(optional_string_arg("metric", &metric)?.as_deref())?;
        let i = layer_index(&layer)?;
        let field = self
            .core
            .distance_field(i, &name, metric)
            .map_err(|e| rig_error(&e))?;
        let out = js_sys::Object::new();
        set(&out, "width", &JsValue::from(field.width()))?;
        set(&out, "height", &JsValue::from(field.height()))?;
        set(&out, "values", &Float32Array::from(field.values()))?;
        Ok(out.into())
    }

    /// Skins a layer (default 0) under `pose` (pose JSON as an object or text) into `out`
    /// (a `Float32Array` of 2 floats per vertex, allocated when absent) and returns it.
    ///
    /// Throws `BAD_POSE` (unknown bone, non-finite numbers), `NOT_FOUND` or `BAD_ARGUMENT`
    /// (wrong `out` length); `out` is then untouched.
    pub fn skin(
        &self,
        #[wasm_bindgen(unchecked_param_type = "PoseJson | string")] pose: &JsValue,
        #[wasm_bindgen(unchecked_optional_param_type = "number | null")] layer: JsValue,
        #[wasm_bindgen(unchecked_optional_param_type = "Float32Array | null")] out: JsValue,
    ) -> Result<Float32Array, JsValue> {
        let text = json_text("pose", pose)?;
        let pose = Pose::from_json(&text).map_err(|e| js_error("BAD_POSE", &e.to_string()))?;
        self.skin_pose(&pose, &layer, optional_out(out))
    }

    /// Head and tail of every bone under `pose`, `[hx, hy, tx, ty]` per bone in skeleton
    /// order, image pixels (for drawing bones).
    ///
    /// Throws `BAD_POSE`.
    #[wasm_bindgen(js_name = poseBones)]
    pub fn pose_bones(
        &self,
        #[wasm_bindgen(unchecked_param_type = "PoseJson | string")] pose: &JsValue,
    ) -> Result<Float32Array, JsValue> {
        let text = json_text("pose", pose)?;
        let pose = Pose::from_json(&text).map_err(|e| js_error("BAD_POSE", &e.to_string()))?;
        let bones = self.core.posed_bones(&pose).map_err(|e| rig_error(&e))?;
        let flat: Vec<f32> = bones
            .iter()
            .flat_map(|[h, t]| [h.x, h.y, t.x, t.y])
            .collect();
        Ok(Float32Array::from(flat.as_slice()))
    }

    /// Inverse kinematics: starting from `pose`, turns the bones of `request.bones` so the
    /// chain's end reaches toward `request.target`, and returns the new pose (pose JSON).
    ///
    /// Throws `BAD_POSE`, `NOT_FOUND` (unknown bone) or `BAD_ARGUMENT` (bad request).
    #[wasm_bindgen(js_name = solveIk, unchecked_return_type = "PoseJson")]
    pub fn solve_ik(
        &self,
        #[wasm_bindgen(unchecked_param_type = "PoseJson | string")] pose: &JsValue,
        #[wasm_bindgen(unchecked_param_type = "IkRequest")] request: &JsValue,
    ) -> Result<JsValue, JsValue> {
        let text = json_text("pose", pose)?;
        let pose = Pose::from_json(&text).map_err(|e| js_error("BAD_POSE", &e.to_string()))?;
        let request_text = json_text("request", request)?;
        let r: JsIkRequest = json::from_str(&request_text)
            .map_err(|e| js_error("BAD_ARGUMENT", &format!("bad IK request: {e}")))?;
        let mut options = IkOptions::default();
        if let Some(v) = r.mix {
            options = options.with_mix(v);
        }
        if let Some(v) = r.bend_clockwise {
            options = options.with_bend_clockwise(v);
        }
        if let Some(v) = r.stretch {
            options = options.with_stretch(v);
        }
        if let Some(v) = r.iterations {
            options = options.with_max_iterations(v);
        }
        let target = glam::Vec2::from(r.target);
        let solved = self
            .core
            .solve_ik(&pose, &r.bones, target, &options)
            .map_err(|e| rig_error(&e))?;
        js_sys::JSON::parse(&json::to_string(&solved))
    }

    /// Skins a layer at `time` seconds of clip `name`, as `skin`; `loop` as `sampleClip`
    /// (default `true`).
    ///
    /// Throws `NOT_FOUND` for an unknown clip, `BAD_ARGUMENT` as `sampleClip`, or as `skin`.
    #[wasm_bindgen(js_name = skinClip)]
    pub fn skin_clip(
        &self,
        #[wasm_bindgen(unchecked_param_type = "string")] name: JsValue,
        #[wasm_bindgen(unchecked_param_type = "number")] time: JsValue,
        #[wasm_bindgen(unchecked_optional_param_type = "number | null")] layer: JsValue,
        #[wasm_bindgen(unchecked_optional_param_type = "Float32Array | null")] out: JsValue,
        #[wasm_bindgen(js_name = "loop", unchecked_optional_param_type = "boolean | null")]
        wrap: JsValue,
    ) -> Result<Float32Array, JsValue> {
        let pose = self.clip_pose(&name, &time, &wrap)?;
        self.skin_pose(&pose, &layer, optional_out(out))
    }

    /// The pose of clip `name` at `time` seconds, as pose JSON. `loop` (default `true`)
    /// wraps the time into the clip (`time mod duration`, taken before the time is narrowed
    /// to `f32`, so a clock in seconds since the page or process started plays smoothly for
    /// years); `false` holds the first pose before 0 and the last from `duration` on.
    ///
    /// Throws `NOT_FOUND` for an unknown clip, `BAD_ARGUMENT` for a time that is not a
    /// finite number or a `loop` that is not a boolean.
    #[wasm_bindgen(js_name = sampleClip, unchecked_return_type = "PoseJson")]
    pub fn sample_clip(
        &self,
        #[wasm_bindgen(unchecked_param_type = "string")] name: JsValue,
        #[wasm_bindgen(unchecked_param_type = "number")] time: JsValue,
        #[wasm_bindgen(js_name = "loop", unchecked_optional_param_type = "boolean | null")]
        wrap: JsValue,
    ) -> Result<JsValue, JsValue> {
        let pose = self.clip_pose(&name, &time, &wrap)?;
        js_sys::JSON::parse(&json::to_string(&pose))
    }

    /// The drawing order (layer indices, back to front) at `time` seconds of clip `name`:
    /// `drawOrder()` with the clip's last draw-order key at or before that time applied (the
    /// layers the key names take, in its order, the places they hold; the others keep
    /// theirs). `loop` as `sampleClip`.
    ///
    /// Throws as `sampleClip`.
    #[wasm_bindgen(js_name = clipDrawOrder)]
    pub fn clip_draw_order(
        &self,
        #[wasm_bindgen(unchecked_param_type = "string")] name: JsValue,
        #[wasm_bindgen(unchecked_param_type = "number")] time: JsValue,
        #[wasm_bindgen(js_name = "loop", unchecked_optional_param_type = "boolean | null")]
        wrap: JsValue,
    ) -> Result<Vec<u32>, JsValue> {
        let (name, time, wrap) = self.clip_at(&name, &time, &wrap)?;
        let order = self
            .core
            .clip_draw_order(&name, time, wrap)
            .map_err(|e| rig_error(&e))?;
        Ok(order
            .into_iter()
            .map(|i| u32::try_from(i).unwrap_or(u32::MAX))
            .collect())
    }

    /// The length of clip `name` in seconds.
    ///
    /// Throws `NOT_FOUND` for an unknown clip, `BAD_ARGUMENT` for a name that is not a string.
    #[wasm_bindgen(js_name = clipDuration)]
    pub fn clip_duration(
        &self,
        #[wasm_bindgen(unchecked_param_type = "string")] name: JsValue,
    ) -> Result<f64, JsValue> {
        let name = string_arg("name", &name)?;
        let clip = self.core.clip(&name).map_err(|e| rig_error(&e))?;
        Ok(f64::from(clip.duration))
    }

    /// Adds a clip (clip JSON as an object or text), replacing one of the same name.
    ///
    /// Throws `BAD_DOCUMENT` (invalid clip or unknown bone or layer) or `LIMIT` (too many
    /// keys); the rig is then unchanged.
    #[wasm_bindgen(js_name = setClip)]
    pub fn set_clip(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "object | string")] clip: &JsValue,
    ) -> Result<(), JsValue> {
        let text = json_text("clip", clip)?;
        let clip = Clip::from_json(&text).map_err(|e| {
            let code = match e {
                crate::animation::AnimationError::Limit(_) => "LIMIT",
                _ => "BAD_DOCUMENT",
            };
            js_error(code, &e.to_string())
        })?;
        self.core.set_clip(clip).map_err(|e| rig_error(&e))
    }

    /// Renders the rig under `pose` (pose JSON, object or text) to PNG bytes at `scale`
    /// (default 1) times the canvas size, with the core's software rasterizer.
    ///
    /// Throws `BAD_POSE`, `LIMIT` or `BAD_ARGUMENT`.
    #[cfg(feature = "authoring")]
    #[wasm_bindgen(js_name = renderPose)]
    pub fn render_pose(
        &self,
        #[wasm_bindgen(unchecked_param_type = "PoseJson | string")] pose: &JsValue,
        #[wasm_bindgen(unchecked_optional_param_type = "number | null")] scale: JsValue,
    ) -> Result<Vec<u8>, JsValue> {
        // As f32: a scale past its range is infinite, which the renderer refuses.
        let scale = super::number_arg("scale", &scale)?.map_or(1.0, |s| s as f32);
        let text = json_text("pose", pose)?;
        let pose = Pose::from_json(&text).map_err(|e| js_error("BAD_POSE", &e.to_string()))?;
        let image = self
            .core
            .render_pose(&pose, scale)
            .map_err(|e| rig_error(&e))?;
        crate::render::encode_png(&image).map_err(|e| rig_error(&RigError::Render(e)))
    }

    /// A PNG contact sheet at rest: the sprite with its wireframe and bones, then one heat
    /// map tile per bone (in skeleton order).
    ///
    /// Throws `LIMIT` when the sheet would be too large.
    #[cfg(feature = "authoring")]
    #[wasm_bindgen(js_name = renderPreview)]
    pub fn render_preview(&self) -> Result<Vec<u8>, JsValue> {
        self.core.render_preview().map_err(|e| rig_error(&e))
    }

    /// Exports the rig as Spine 4.x JSON with its atlas and atlas page:
    /// `{json, atlas, page, png}` (`png` a `Uint8Array`, `page` the file name the atlas
    /// gives it). `name` (default `"skeleton"`) is the base of that name (`NAME.png`, made
    /// a plain file name that is valid on every system). See docs/FORMAT.md, "Exports".
    ///
    /// Throws `BAD_DOCUMENT` (a layer without an embedded image), `BAD_IMAGE` or `LIMIT`.
    #[cfg(feature = "authoring")]
    #[wasm_bindgen(js_name = exportSpine, unchecked_return_type = "SpineExport")]
    pub fn export_spine(
        &self,
        #[wasm_bindgen(unchecked_optional_param_type = "string | null")] name: JsValue,
    ) -> Result<JsValue, JsValue> {
        let options = export_options(optional_string_arg("name", &name)?);
        let exported = crate::export::spine::to_spine(self.core.document(), &options)
            .map_err(|e| export_error(&e))?;
        let out = js_sys::Object::new();
        set(&out, "json", &JsValue::from_str(&exported.json))?;
        set(&out, "atlas", &JsValue::from_str(&exported.atlas))?;
        set(&out, "page", &JsValue::from_str(&exported.page))?;
        set(
            &out,
            "png",
            &js_sys::Uint8Array::from(exported.png.as_slice()),
        )?;
        Ok(out.into())
    }

    /// Exports the rig as a glTF 2.0 `.gltf` JSON text with the buffer and images embedded
    /// as `data:` URIs. `name` (default `"skeleton"`) names the scene and skin.
    ///
    /// Throws as `exportSpine`.
    #[cfg(feature = "authoring")]
    #[wasm_bindgen(js_name = exportGltf)]
    pub fn export_gltf(
        &self,
        #[wasm_bindgen(unchecked_optional_param_type = "string | null")] name: JsValue,
    ) -> Result<String, JsValue> {
        let options = export_options(optional_string_arg("name", &name)?);
        crate::export::gltf::to_gltf(self.core.document(), &options).map_err(|e| export_error(&e))
    }

    /// Exports the rig as binary glTF 2.0 (`.glb` bytes).
    ///
    /// Throws as `exportSpine`.
    #[cfg(feature = "authoring")]
    #[wasm_bindgen(js_name = exportGlb)]
    pub fn export_glb(
        &self,
        #[wasm_bindgen(unchecked_optional_param_type = "string | null")] name: JsValue,
    ) -> Result<Vec<u8>, JsValue> {
        let options = export_options(optional_string_arg("name", &name)?);
        crate::export::gltf::to_glb(self.core.document(), &options).map_err(|e| export_error(&e))
    }

    /// Names of the layers, in list order.
    #[wasm_bindgen(getter, js_name = layerNames)]
    #[must_use]
    pub fn layer_names(&self) -> Vec<String> {
        self.core
            .document()
            .layers
            .iter()
            .map(|l| l.name.clone())
            .collect()
    }

    /// Layer indices back to front (by draw order, ties in list order).
    #[wasm_bindgen(js_name = drawOrder)]
    #[must_use]
    pub fn draw_order(&self) -> Vec<u32> {
        self.core
            .draw_order()
            .into_iter()
            .map(|i| u32::try_from(i).unwrap_or(u32::MAX))
            .collect()
    }

    /// Adds a layer meshed from another PNG (placed at the canvas origin); returns its index.
    ///
    /// Throws `BAD_ARGUMENT` (name empty or taken), `BAD_IMAGE`, `LIMIT` or `BAD_OPTION`.
    #[cfg(feature = "authoring")]
    #[wasm_bindgen(js_name = addLayerPng)]
    pub fn add_layer_png(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "string")] name: JsValue,
        #[wasm_bindgen(unchecked_param_type = "Uint8Array")] png: &JsValue,
    ) -> Result<usize, JsValue> {
        let name = string_arg("name", &name)?;
        let png = bytes("png", png)?;
        self.core
            .add_layer_png(&name, &png)
            .map_err(|e| rig_error(&e))
    }

    /// Splits a layer (default 0) into one layer per island the mesh keeps (islands under
    /// `minIslandArea` are left out); returns how many it became. Weights of the new layers
    /// are dropped.
    ///
    /// Throws `NOT_FOUND` or `BAD_OPTION`, `BAD_ARGUMENT` when a part's name (`name.1`, ...)
    /// is already a layer's; the rig is then unchanged.
    #[cfg(feature = "authoring")]
    #[wasm_bindgen(js_name = splitIslands)]
    pub fn split_islands(
        &mut self,
        #[wasm_bindgen(unchecked_optional_param_type = "number | null")] layer: JsValue,
    ) -> Result<usize, JsValue> {
        let i = layer_index(&layer)?;
        self.core.split_islands(i).map_err(|e| rig_error(&e))
    }

    /// Sets the bones allowed to influence a layer (`null` for all); its weights are dropped.
    ///
    /// Throws `NOT_FOUND` for an unknown layer or bone. An empty list is kept, but
    /// `computeWeights` and `moveBone` then throw `BAD_OPTION` naming the layer until it has
    /// bones.
    #[cfg(feature = "authoring")]
    #[wasm_bindgen(js_name = setLayerBones)]
    pub fn set_layer_bones(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "number")] layer: JsValue,
        #[wasm_bindgen(unchecked_param_type = "string[] | null")] bones: &JsValue,
    ) -> Result<(), JsValue> {
        let i = required_layer(&layer)?;
        let names: Option<Vec<String>> = if bones.is_null() || bones.is_undefined() {
            None
        } else {
            Some(json::from_str(&json_text("bones", bones)?).map_err(|e| {
                js_error(
                    "BAD_ARGUMENT",
                    &format!("bones must be an array of names: {e}"),
                )
            })?)
        };
        self.core
            .set_layer_bones(i, names)
            .map_err(|e| rig_error(&e))
    }

    /// Sets a layer's draw order (lower draws first) and visibility.
    ///
    /// Throws `NOT_FOUND` for an unknown layer, `BAD_ARGUMENT` for a non-integer order or a
    /// `visible` that is not a boolean.
    #[wasm_bindgen(js_name = setLayerDisplay)]
    pub fn set_layer_display(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "number")] layer: JsValue,
        #[wasm_bindgen(js_name = drawOrder, unchecked_param_type = "number")] draw_order: JsValue,
        #[wasm_bindgen(unchecked_param_type = "boolean")] visible: JsValue,
    ) -> Result<(), JsValue> {
        let i = required_layer(&layer)?;
        let draw_order = super::number_arg("drawOrder", &draw_order)?
            .ok_or_else(|| js_error("BAD_ARGUMENT", "drawOrder must be a whole number"))?;
        let visible = visible
            .as_bool()
            .ok_or_else(|| js_error("BAD_ARGUMENT", "visible must be true or false"))?;
        // Every i32, as documents hold (`abs()` refused i32::MIN).
        if !draw_order.is_finite()
            || draw_order.fract() != 0.0
            || !(f64::from(i32::MIN)..=f64::from(i32::MAX)).contains(&draw_order)
        {
            return Err(js_error(
                "BAD_ARGUMENT",
                &format!(
                    "drawOrder must be a whole number from -2147483648 to 2147483647, got {draw_order}"
                ),
            ));
        }
        self.core
            .set_layer_display(i, draw_order as i32, visible)
            .map_err(|e| rig_error(&e))
    }

    /// Names of the clips.
    #[wasm_bindgen(getter, js_name = clipNames)]
    #[must_use]
    pub fn clip_names(&self) -> Vec<String> {
        self.core
            .document()
            .clips
            .iter()
            .map(|c| c.name.clone())
            .collect()
    }

    /// The skinning mode: `"linear"` or `"dualComplex"`.
    #[wasm_bindgen(getter)]
    #[must_use]
    pub fn skinning(&self) -> String {
        match self.core.document().skinning {
            SkinMode::Linear => "linear".into(),
            SkinMode::DualComplex => "dualComplex".into(),
        }
    }

    /// Sets the skinning mode: `"linear"` or `"dualComplex"`.
    ///
    /// Throws `BAD_OPTION` for any other value.
    #[wasm_bindgen(setter)]
    pub fn set_skinning(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "string")] mode: JsValue,
    ) -> Result<(), JsValue> {
        let Some(mode) = mode.as_string() else {
            return Err(js_error(
                "BAD_OPTION",
                "skinning must be \"linear\" or \"dualComplex\", got a value that is not a string",
            ));
        };
        let mode = match mode.as_str() {
            "linear" => SkinMode::Linear,
            "dualComplex" => SkinMode::DualComplex,
            other => {
                return Err(js_error(
                    "BAD_OPTION",
                    &format!("skinning must be \"linear\" or \"dualComplex\", got \"{other}\""),
                ))
            }
        };
        self.core.set_skinning(mode);
        Ok(())
    }
}

impl Rig {
    /// The pose of a clip at a time, both arguments and `loop` checked (`sampleClip`).
    fn clip_pose(&self, name: &JsValue, time: &JsValue, wrap: &JsValue) -> Result<Pose, JsValue> {
        let (name, time, wrap) = self.clip_at(name, time, wrap)?;
        self.core
            .sample_clip(&name, time, wrap)
            .map_err(|e| rig_error(&e))
    }

    /// The clip methods' arguments checked: the clip's name, the time wrapped into it in
    /// `f64` (then narrowed), and `loop`.
    fn clip_at(
        &self,
        name: &JsValue,
        time: &JsValue,
        wrap: &JsValue,
    ) -> Result<(String, f32, Wrap), JsValue> {
        let name = string_arg("name", name)?;
        let time = clip_time(time)?;
        let wrap = clip_wrap(wrap)?;
        let clip = self.core.clip(&name).map_err(|e| rig_error(&e))?;
        let time = clip.wrap_time_f64(time, wrap);
        Ok((name, time, wrap))
    }

    fn layer(&self, i: usize) -> Result<&crate::document::Layer, JsValue> {
        let layers = &self.core.document().layers;
        layers.get(i).ok_or_else(|| {
            js_error(
                "NOT_FOUND",
                &format!("no layer {i} (the rig has {})", layers.len()),
            )
        })
    }

    fn skin_pose(
        &self,
        pose: &Pose,
        layer: &JsValue,
        out: Option<Float32Array>,
    ) -> Result<Float32Array, JsValue> {
        let i = layer_index(layer)?;
        let expected = self.layer(i)?.mesh.vertices.len();
        // Only a fresh view of `out`'s memory is used, never `out` itself (see
        // `super::float32_out`); `out` is what the call returns.
        let view = out.as_ref().map(|o| float32_out(o)).transpose()?;
        let layer_positions = self.core.skin_layer(pose, i).map_err(|e| rig_error(&e))?;
        // The length after skinning, which allocates and may grow wasm memory: that detaches
        // `out` if it is a view of it (a detached array has length 0), and nothing below
        // allocates before the copy.
        if let Some(v) = &view {
            if v.length() as usize != expected {
                return Err(js_error(
                    "BAD_ARGUMENT",
                    &format!("out has {} floats, expected {expected}", v.length()),
                ));
            }
        }
        match (out, view) {
            (Some(out), Some(view)) => {
                view.copy_from(&layer_positions);
                Ok(out)
            }
            _ => Ok(Float32Array::from(layer_positions.as_slice())),
        }
    }
}

/// `[x, y]`: a JS array of exactly two numbers (any number, NaN included: the callee
/// checks finiteness), or `None`. Read through `Reflect`, which catches what a proxy's trap
/// throws (see [`super::float32_out`]).
fn point(v: &JsValue) -> Option<[f32; 2]> {
    if !super::is_array("a point", v).ok()? {
        return None;
    }
    let len = js_sys::Reflect::get(v, &JsValue::from_str("length")).ok()?;
    if len.as_f64() != Some(2.0) {
        return None;
    }
    let at = |i: u32| js_sys::Reflect::get_u32(v, i).ok()?.as_f64();
    Some([at(0)? as f32, at(1)? as f32])
}

fn set(object: &js_sys::Object, key: &str, value: &JsValue) -> Result<(), JsValue> {
    js_sys::Reflect::set(object, &JsValue::from_str(key), value).map(|_| ())
}
