//! Skinning exports: a `Skinner` holds rest positions and influences in wasm memory once, then
//! skins a pose per frame into a caller's `Float32Array` with no allocation on the JS side.

use super::{js_error, whole_number};
use crate::skin::{skin, skin_linear_scalar, Influences, SkinError, SkinMatrices, SkinMode};
use glam::{Affine2, Mat2, Vec2};
use js_sys::{Float32Array, Uint16Array};
use wasm_bindgen::prelude::*;

fn skin_error(e: &SkinError) -> JsValue {
    js_error("BAD_ARGUMENT", &e.to_string())
}

fn floats(name: &str, value: &JsValue) -> Result<Vec<f32>, JsValue> {
    value
        .dyn_ref::<Float32Array>()
        .map(Float32Array::to_vec)
        .ok_or_else(|| js_error("BAD_ARGUMENT", &format!("{name} must be a Float32Array")))
}

fn mode(value: Option<String>) -> Result<SkinMode, JsValue> {
    match value.as_deref() {
        None | Some("linear") => Ok(SkinMode::Linear),
        Some("dualComplex") => Ok(SkinMode::DualComplex),
        Some(other) => Err(js_error(
            "BAD_OPTION",
            &format!("skinning mode must be \"linear\" or \"dualComplex\", got \"{other}\""),
        )),
    }
}

/// Skins one mesh: rest positions and per-vertex influences are set once, poses per frame.
#[wasm_bindgen]
pub struct Skinner {
    rest: Vec<f32>,
    k: usize,
    bones: Vec<u16>,
    values: Vec<f32>,
    bone_count: usize,
    out: Vec<f32>,
}

#[wasm_bindgen]
impl Skinner {
    /// `rest`: `[x0, y0, x1, y1, ...]` in image pixels; `influences` per vertex (1..8);
    /// `bones` (`Uint16Array`) and `values` (`Float32Array`) with `influences` entries per
    /// vertex; `boneCount`, the number of bones every later pose gives.
    ///
    /// Throws an `Error` with `code` `BAD_ARGUMENT` when the arrays do not fit together.
    #[wasm_bindgen(constructor)]
    pub fn new(
        #[wasm_bindgen(unchecked_param_type = "Float32Array")] rest: &JsValue,
        influences: f64,
        #[wasm_bindgen(unchecked_param_type = "Uint16Array")] bones: &JsValue,
        #[wasm_bindgen(unchecked_param_type = "Float32Array")] values: &JsValue,
        #[wasm_bindgen(js_name = boneCount)] bone_count: f64,
    ) -> Result<Skinner, JsValue> {
        let k = whole_number("influences", influences, 8.0)? as usize;
        let bone_count = whole_number("boneCount", bone_count, 65_536.0)? as usize;
        let rest = floats("rest", rest)?;
        let bones = bones
            .dyn_ref::<Uint16Array>()
            .map(Uint16Array::to_vec)
            .ok_or_else(|| js_error("BAD_ARGUMENT", "bones must be a Uint16Array"))?;
        let values = floats("values", values)?;
        let checked =
            Influences::new(k, &bones, &values, bone_count).map_err(|e| skin_error(&e))?;
        let expected = checked.vertex_count() * 2;
        if rest.len() != expected {
            return Err(skin_error(&SkinError::PositionLength {
                expected,
                actual: rest.len(),
            }));
        }
        let out = rest.clone();
        Ok(Skinner {
            rest,
            k,
            bones,
            values,
            bone_count,
            out,
        })
    }

    /// Number of vertices.
    #[wasm_bindgen(getter, js_name = vertexCount)]
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.rest.len() / 2
    }

    /// Skins with one transform per bone, 6 floats each `[a, b, c, d, e, f]` as in canvas
    /// `setTransform` (`x' = a·x + c·y + e`, `y' = b·x + d·y + f`, image pixels to image
    /// pixels), into `out` (a `Float32Array` of `2 * vertexCount`). `mode` is `"linear"`
    /// (default) or `"dualComplex"`.
    ///
    /// Throws an `Error` with `code` `BAD_ARGUMENT` or `BAD_OPTION`; `out` is then untouched.
    pub fn skin(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "Float32Array")] transforms: &JsValue,
        out: &Float32Array,
        #[wasm_bindgen(unchecked_param_type = "\"linear\" | \"dualComplex\"")] mode_name: Option<
            String,
        >,
    ) -> Result<(), JsValue> {
        let mode = mode(mode_name)?;
        self.run(transforms, out, |rest, inf, m, o| {
            skin(mode, rest, inf, m, o)
        })
    }

    /// Linear blend skinning on the scalar path (for comparison with the SIMD one).
    ///
    /// Throws as `skin`.
    #[wasm_bindgen(js_name = skinScalar)]
    pub fn skin_scalar(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "Float32Array")] transforms: &JsValue,
        out: &Float32Array,
    ) -> Result<(), JsValue> {
        self.run(transforms, out, skin_linear_scalar)
    }

    fn run(
        &mut self,
        transforms: &JsValue,
        out: &Float32Array,
        kernel: impl FnOnce(&[f32], &Influences<'_>, &SkinMatrices, &mut [f32]) -> Result<(), SkinError>,
    ) -> Result<(), JsValue> {
        let flat = floats("transforms", transforms)?;
        if flat.len() != self.bone_count * 6 {
            return Err(js_error(
                "BAD_ARGUMENT",
                &format!(
                    "transforms has {} floats, expected {} (6 for each of {} bones)",
                    flat.len(),
                    self.bone_count * 6,
                    self.bone_count
                ),
            ));
        }
        if out.length() as usize != self.out.len() {
            return Err(js_error(
                "BAD_ARGUMENT",
                &format!(
                    "out has {} floats, expected {}",
                    out.length(),
                    self.out.len()
                ),
            ));
        }
        let affines: Vec<Affine2> = flat
            .chunks_exact(6)
            .map(|m| {
                Affine2::from_mat2_translation(
                    Mat2::from_cols(Vec2::new(m[0], m[1]), Vec2::new(m[2], m[3])),
                    Vec2::new(m[4], m[5]),
                )
            })
            .collect();
        let matrices = SkinMatrices::new(&affines).map_err(|e| skin_error(&e))?;
        // Checked once in `new`; the arrays cannot change since.
        let influences =
            Influences::revalidated(self.k, &self.bones, &self.values, self.bone_count);
        kernel(&self.rest, &influences, &matrices, &mut self.out).map_err(|e| skin_error(&e))?;
        out.copy_from(&self.out);
        Ok(())
    }
}
