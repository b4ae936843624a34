//! Skinning exports: a `Skinner` holds rest positions and influences in wasm memory once (a
//! core [`crate::skin::Skinner`]), then skins a pose per frame into a caller's `Float32Array` with no
//! allocation on the JS side, or into its own output buffer that JS reads through a view of
//! wasm memory with no copy at all (`skinToView`).

use super::{floats, js_error, number_arg, optional_string_arg, u16s, whole_number};
use crate::skin::{Influences, SkinError, SkinMatrices, SkinMode};
use glam::{Affine2, Mat2, Vec2};
use js_sys::{Float32Array, WebAssembly};
use wasm_bindgen::prelude::*;

/// A number argument that must be given (see [`number_arg`]).
fn required_number(name: &str, value: &JsValue) -> Result<f64, JsValue> {
    number_arg(name, value)?
        .ok_or_else(|| js_error("BAD_ARGUMENT", &format!("{name} must be a number")))
}

fn skin_error(e: &SkinError) -> JsValue {
    js_error("BAD_ARGUMENT", &e.to_string())
}

/// The skinning mode argument (a `JsValue`: see [`optional_string_arg`]); none is linear.
fn mode(value: &JsValue) -> Result<SkinMode, JsValue> {
    let value = optional_string_arg("mode", value).map_err(|_| {
        js_error(
            "BAD_OPTION",
            "skinning mode must be \"linear\" or \"dualComplex\", got a value that is not a string",
        )
    })?;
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
    skinner: crate::skin::Skinner,
    bone_count: usize,
    /// What `skinToView` and `skinScalar` wrote last (`outputView` is a view of it).
    out: Vec<f32>,
    /// `skin` skins [`CHUNK_VERTICES`] at a time into this (2 floats per vertex), and copies
    /// each chunk out while it is in cache.
    chunk: Vec<f32>,
}

/// Vertices `skin` skins per chunk: 16 KB of positions, well within a core's L1 data cache
/// (of 1024, 2048 and 4096, 2048 measured fastest at 10k and 100k vertices in node 20).
const CHUNK_VERTICES: usize = 2048;

#[wasm_bindgen]
impl Skinner {
    /// `rest`: `[x0, y0, x1, y1, ...]` in image pixels; `influences` per vertex (1..8);
    /// `bones` (`Uint16Array`) and `values` (`Float32Array`) with `influences` entries per
    /// vertex; `boneCount`, the number of bones every later pose gives.
    ///
    /// Throws an `Error` with `code` `BAD_ARGUMENT` when the arrays do not fit together, a
    /// rest position or weight is not finite, or `influences` or `boneCount` is not a whole
    /// number (numbers are not converted: `"4"` is refused).
    #[wasm_bindgen(constructor)]
    pub fn new(
        #[wasm_bindgen(unchecked_param_type = "Float32Array")] rest: &JsValue,
        #[wasm_bindgen(unchecked_param_type = "number")] influences: &JsValue,
        #[wasm_bindgen(unchecked_param_type = "Uint16Array")] bones: &JsValue,
        #[wasm_bindgen(unchecked_param_type = "Float32Array")] values: &JsValue,
        #[wasm_bindgen(js_name = boneCount, unchecked_param_type = "number")] bone_count: &JsValue,
    ) -> Result<Skinner, JsValue> {
        // Numbers are read as they are: `"4"` or an object with `valueOf` is refused.
        let k = whole_number(
            "influences",
            required_number("influences", influences)?,
            1.0,
            8.0,
        )? as usize;
        let bone_count = whole_number(
            "boneCount",
            required_number("boneCount", bone_count)?,
            0.0,
            65_536.0,
        )? as usize;
        let rest = floats("rest", rest)?;
        let bones = u16s("bones", bones)?;
        let values = floats("values", values)?;
        let checked =
            Influences::new(k, &bones, &values, bone_count).map_err(|e| skin_error(&e))?;
        let skinner = crate::skin::Skinner::new(&rest, &checked).map_err(|e| skin_error(&e))?;
        let chunk = vec![0.0; rest.len().min(2 * CHUNK_VERTICES)];
        Ok(Skinner {
            skinner,
            bone_count,
            out: rest,
            chunk,
        })
    }

    /// Number of vertices.
    #[wasm_bindgen(getter, js_name = vertexCount)]
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.skinner.vertex_count()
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
        #[wasm_bindgen(js_name = mode, unchecked_optional_param_type = "\"linear\" | \"dualComplex\"")]
        mode_name: JsValue,
    ) -> Result<(), JsValue> {
        let mode = mode(&mode_name)?;
        let out = &super::float32_out(out)?;
        let matrices = self.matrices(transforms)?;
        self.skinner.set_pose(matrices);
        // Every check that can fail is above or at the first chunk: `transforms` has a matrix
        // for each of `boneCount` bones, every finite, and the layout names no bone past
        // `boneCount`; so no chunk fails after an earlier one was copied to `out`. (Were one
        // to, its error would still be thrown.)
        let n = self.skinner.vertex_count();
        let per_chunk = (self.chunk.len() / 2).max(1);
        let mut view: Option<Float32Array> = None;
        if n == 0 {
            self.check_out(out)?;
        }
        for first in (0..n).step_by(per_chunk) {
            let count = per_chunk.min(n - first);
            let Some(part) = self.chunk.get_mut(..2 * count) else {
                break;
            };
            self.skinner
                .skin_range(mode, first, part)
                .map_err(|e| skin_error(&e))?;
            // After the first chunk, since that may allocate (the first dual-complex use of
            // a pose) and grow wasm memory, which detaches every view of it: `out` itself may
            // be one (`outputView()`), and a detached array has length 0. Nothing allocates
            // after this, so neither `out` nor the chunk's view can be detached below.
            let whole = match &view {
                Some(whole) => whole,
                None => {
                    self.check_out(out)?;
                    view.insert(memory_view(&self.chunk))
                }
            };
            let offset = (2 * first) as u32;
            if count == per_chunk {
                out.set(whole, offset);
            } else {
                out.set(&whole.subarray(0, (2 * count) as u32), offset);
            }
        }
        Ok(())
    }

    /// Skins as `skin` does, into the skinner's own buffer in wasm memory, and returns a
    /// `Float32Array` *view* of it (`2 * vertexCount` floats, no copy). The view shows the
    /// latest pose: every later `skinToView` or `skinScalar` call overwrites it, and it stops being
    /// valid when the skinner is freed or when wasm memory grows (any later call into the
    /// package may grow it; a view of grown memory has length 0). Read it (or copy it, e.g.
    /// upload it to the GPU) before the next call into the package; do not write to it.
    ///
    /// Throws as `skin`; the buffer then keeps the previous pose.
    #[wasm_bindgen(js_name = skinToView)]
    pub fn skin_to_view(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "Float32Array")] transforms: &JsValue,
        #[wasm_bindgen(js_name = mode, unchecked_optional_param_type = "\"linear\" | \"dualComplex\"")]
        mode_name: JsValue,
    ) -> Result<Float32Array, JsValue> {
        let mode = mode(&mode_name)?;
        let matrices = self.matrices(transforms)?;
        self.skinner.set_pose(matrices);
        self.skinner
            .skin(mode, &mut self.out)
            .map_err(|e| skin_error(&e))?;
        Ok(self.output_view())
    }

    /// A `Float32Array` view of the skinner's own output buffer in wasm memory (what the last
    /// `skinToView` or `skinScalar` call wrote; the rest positions before any). Valid as the
    /// view `skinToView` returns is.
    #[wasm_bindgen(js_name = outputView)]
    #[must_use]
    pub fn output_view(&self) -> Float32Array {
        memory_view(&self.out)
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
        let out = &super::float32_out(out)?;
        let matrices = self.matrices(transforms)?;
        // Its length checked after the allocations above, which may grow wasm memory and
        // detach `out` if it is a view of it (see `skin`).
        self.check_out(out)?;
        self.skinner
            .layout()
            .skin_linear_scalar(&matrices, &mut self.out)
            .map_err(|e| skin_error(&e))?;
        out.copy_from(&self.out);
        Ok(())
    }

    /// `BAD_ARGUMENT` unless `out` (a view [`super::float32_out`] made) has a position per
    /// vertex.
    fn check_out(&self, out: &Float32Array) -> Result<(), JsValue> {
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
        Ok(())
    }

    /// The skinning matrices of `transforms`, checked to be one finite matrix per bone.
    fn matrices(&self, transforms: &JsValue) -> Result<SkinMatrices, JsValue> {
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
        let affines: Vec<Affine2> = flat
            .chunks_exact(6)
            .map(|m| {
                Affine2::from_mat2_translation(
                    Mat2::from_cols(Vec2::new(m[0], m[1]), Vec2::new(m[2], m[3])),
                    Vec2::new(m[4], m[5]),
                )
            })
            .collect();
        SkinMatrices::new(&affines).map_err(|e| skin_error(&e))
    }
}

/// A `Float32Array` view of `floats` in wasm memory (no copy); valid until memory grows.
fn memory_view(floats: &[f32]) -> Float32Array {
    let memory: WebAssembly::Memory = wasm_bindgen::memory().unchecked_into();
    // wasm32 addresses are 32-bit; an `f32` slice is 4-byte aligned.
    let byte_offset = floats.as_ptr() as usize as u32;
    Float32Array::new_with_byte_offset_and_length(
        &memory.buffer(),
        byte_offset,
        u32::try_from(floats.len()).unwrap_or(0),
    )
}
