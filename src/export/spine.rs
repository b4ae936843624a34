//! Spine JSON export (the Spine 4.x skeleton data format by Esoteric Software), with its
//! `.atlas` and one atlas page PNG.
//!
//! - `skeleton`: `spine` version [`SPINE_VERSION`], `x`, `y`, `width`, `height` of the image
//!   (the image spans `(0, 0)` to `(width, height)`, y up).
//! - `bones`: the added root, then every bone parent-first, each with `x`, `y`, `rotation`
//!   (degrees, counter-clockwise, y up), `length`, `scaleX`, `scaleY`.
//! - `slots`: one per layer in draw order (back to front), on the root bone; a hidden layer's
//!   slot has no attachment.
//! - `skins`: a `default` skin with one weighted `mesh` per layer: `uvs`, `triangles`,
//!   `hull` (the outer-boundary vertices come first, in loop order), `edges` (boundary
//!   edges, indices times 2 as Spine writes them), `width`, `height` and `vertices` in the
//!   weighted encoding (per vertex: bone count, then `bone, bind x, bind y, weight`, bind
//!   positions in the bone's own rest frame).
//! - `animations`: per clip, bone `rotate`, `translate` and `scale` timelines (`time`,
//!   values, `curve`: `"stepped"` or the Bezier control points in absolute time and value,
//!   four numbers per value) and `drawOrder` keys (`offsets` of every slot).
//!
//! Spine evaluates a Bezier curve as 10 straight pieces; each sprite-rig Bezier segment is
//! split (exactly, by de Casteljau) until that approximation is within the
//! [`ExportOptions`] tolerances of sprite-rig's exact curve.
//!
//! The atlas has one page, `NAME.png`: the image itself when every layer uses one image,
//! otherwise the images stacked top to bottom, 2 px apart. One region per image, named
//! after it; a mesh's `path` names its region.

use super::{
    keyed_draw_order, num, rotation_keys, scale_keys, translation_keys, Channel, ExportError,
    ExportKey, ExportOptions, Model,
};
use crate::animation::Interpolation;
use crate::mask::RgbaImage;
use serde_json::{json, Map, Value};

/// The Spine version written in `skeleton.spine`.
pub const SPINE_VERSION: &str = "4.2.0";

/// Pixels between images stacked on the atlas page.
const PAGE_PADDING: u32 = 2;

/// Most halvings of one Bezier segment (up to 2^12 pieces).
const MAX_SPLIT_DEPTH: u32 = 12;

/// A Spine export: the three files that open together.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpineExport {
    /// The skeleton JSON (`NAME.json`).
    pub json: String,
    /// The atlas text (`NAME.atlas`), naming the page `NAME.png`.
    pub atlas: String,
    /// The atlas page (`NAME.png`).
    pub png: Vec<u8>,
}

/// Exports `doc` as Spine JSON, atlas and page.
///
/// # Errors
/// [`ExportError::Document`] for a document that does not validate,
/// [`ExportError::NoImage`] / [`ExportError::NotEmbedded`] for a layer without embedded
/// pixels, [`ExportError::Image`] when the page cannot be built.
pub fn to_spine(
    doc: &crate::document::RigDocument,
    options: &ExportOptions,
) -> Result<SpineExport, ExportError> {
    let model = Model::new(doc)?;
    let (png, page_size, regions) = atlas_page(&model)?;
    let root_name = model
        .bones
        .first()
        .map(|b| b.name.clone())
        .unwrap_or_default();
    let bones: Vec<Value> = model
        .bones
        .iter()
        .map(|b| {
            let mut m = Map::new();
            m.insert("name".into(), json!(b.name));
            if let Some(p) = b.parent.and_then(|p| model.bones.get(p)) {
                m.insert("parent".into(), json!(p.name));
            }
            m.insert("length".into(), num(b.length));
            m.insert("x".into(), num(b.x));
            m.insert("y".into(), num(b.y));
            m.insert("rotation".into(), num(b.rotation));
            m.insert("scaleX".into(), json!(1));
            m.insert("scaleY".into(), json!(1));
            Value::Object(m)
        })
        .collect();
    let slots: Vec<Value> = model
        .layers
        .iter()
        .map(|l| {
            let mut m = Map::new();
            m.insert("name".into(), json!(l.name));
            m.insert("bone".into(), json!(root_name));
            if l.visible {
                m.insert("attachment".into(), json!(l.name));
            }
            Value::Object(m)
        })
        .collect();
    let mut attachments = Map::new();
    for layer in &model.layers {
        let image = model.images.get(layer.image);
        let mut vertices = Vec::new();
        for (p, influences) in layer.positions_px.iter().zip(&layer.influences) {
            let world = model.to_export(*p);
            vertices.push(json!(influences.len()));
            for &(bone, weight) in influences {
                let bind = model
                    .bones
                    .get(bone)
                    .map_or(world, |b| b.world.inverse().transform_point2(world));
                vertices.push(json!(bone));
                vertices.push(num(bind.x));
                vertices.push(num(bind.y));
                vertices.push(num(f64::from(weight)));
            }
        }
        let mut mesh = Map::new();
        mesh.insert("type".into(), json!("mesh"));
        if let Some(image) = image {
            if image.name != layer.name {
                mesh.insert("path".into(), json!(image.name));
            }
        }
        mesh.insert(
            "uvs".into(),
            Value::Array(
                layer
                    .uvs
                    .iter()
                    .flat_map(|uv| [num(f64::from(uv[0])), num(f64::from(uv[1]))])
                    .collect(),
            ),
        );
        mesh.insert(
            "triangles".into(),
            json!(layer.triangles.iter().flatten().collect::<Vec<_>>()),
        );
        mesh.insert("vertices".into(), Value::Array(vertices));
        mesh.insert("hull".into(), json!(layer.hull));
        mesh.insert(
            "edges".into(),
            json!(layer
                .edges
                .iter()
                .flatten()
                .map(|&v| u64::from(v) * 2)
                .collect::<Vec<_>>()),
        );
        let (w, h) = image.map_or((0, 0), |i| (i.pixels.width(), i.pixels.height()));
        mesh.insert("width".into(), json!(w));
        mesh.insert("height".into(), json!(h));
        let mut by_name = Map::new();
        by_name.insert(layer.name.clone(), Value::Object(mesh));
        attachments.insert(layer.name.clone(), Value::Object(by_name));
    }
    let mut animations = Map::new();
    for clip in &doc.clips {
        animations.insert(clip.name.clone(), animation(&model, clip, options));
    }
    let out = json!({
        "skeleton": {
            "hash": "",
            "spine": SPINE_VERSION,
            "x": 0,
            "y": 0,
            "width": doc.width,
            "height": doc.height,
            "images": "./",
            "audio": "",
        },
        "bones": bones,
        "slots": slots,
        "skins": [{"name": "default", "attachments": attachments}],
        "animations": animations,
    });
    let json = serde_json::to_string(&out).map_err(|e| ExportError::Image(e.to_string()))?;
    let mut atlas = format!(
        "{}.png\nsize: {},{}\nformat: RGBA8888\nfilter: Linear,Linear\nrepeat: none\npma: false\n",
        options.name, page_size.0, page_size.1
    );
    for (name, [x, y, w, h]) in &regions {
        atlas.push_str(&format!("{name}\nbounds: {x},{y},{w},{h}\n"));
    }
    Ok(SpineExport { json, atlas, png })
}

type Region = (String, [u32; 4]);

/// The atlas page: PNG bytes, size, and one region per image.
type Page = (Vec<u8>, (u32, u32), Vec<Region>);

/// The page PNG, its size and one region per image.
fn atlas_page(model: &Model<'_>) -> Result<Page, ExportError> {
    if let [only] = model.images.as_slice() {
        let (w, h) = (only.pixels.width(), only.pixels.height());
        return Ok((
            only.png.clone(),
            (w, h),
            vec![(only.name.clone(), [0, 0, w, h])],
        ));
    }
    let width = model
        .images
        .iter()
        .map(|i| i.pixels.width())
        .max()
        .unwrap_or(1)
        .max(1);
    let mut regions = Vec::new();
    let mut y = 0u32;
    for image in &model.images {
        let h = image.pixels.height();
        regions.push((image.name.clone(), [0, y, image.pixels.width(), h]));
        y = y
            .checked_add(h + PAGE_PADDING)
            .ok_or_else(|| ExportError::TooLarge("atlas page".into()))?;
    }
    let height = y.saturating_sub(PAGE_PADDING).max(1);
    crate::limits::check_image_size(width, height)
        .map_err(|e| ExportError::TooLarge(e.to_string()))?;
    let mut rgba = vec![0u8; width as usize * height as usize * 4];
    for (image, (_, [_, top, w, _])) in model.images.iter().zip(&regions) {
        let row_bytes = *w as usize * 4;
        for (r, row) in image.pixels.as_rgba().chunks_exact(row_bytes).enumerate() {
            let start = ((*top as usize + r) * width as usize) * 4;
            if let Some(dst) = rgba.get_mut(start..start + row_bytes) {
                dst.copy_from_slice(row);
            }
        }
    }
    let page =
        RgbaImage::from_rgba(width, height, rgba).map_err(|e| ExportError::Image(e.to_string()))?;
    let png = crate::render::encode_png(&page).map_err(|e| ExportError::Image(e.to_string()))?;
    Ok((png, (width, height), regions))
}

fn animation(model: &Model<'_>, clip: &crate::animation::Clip, options: &ExportOptions) -> Value {
    let mut bones = Map::new();
    for (name, track) in &clip.bones {
        let mut timelines = Map::new();
        if !track.rotate.is_empty() {
            let keys = rotation_keys(track, clip.duration);
            timelines.insert(
                "rotate".into(),
                timeline(&keys, &["value"], options.tolerance(Channel::Rotate)),
            );
        }
        if !track.translate.is_empty() {
            let keys = translation_keys(&track.translate, clip.duration);
            timelines.insert(
                "translate".into(),
                timeline(&keys, &["x", "y"], options.tolerance(Channel::Translate)),
            );
        }
        if !track.scale.is_empty() {
            let keys = scale_keys(&track.scale, clip.duration);
            timelines.insert(
                "scale".into(),
                timeline(&keys, &["x", "y"], options.tolerance(Channel::Scale)),
            );
        }
        if !timelines.is_empty() {
            bones.insert(name.clone(), Value::Object(timelines));
        }
    }
    let mut out = Map::new();
    if !bones.is_empty() {
        out.insert("bones".into(), Value::Object(bones));
    }
    if !clip.draw_order.is_empty() {
        let keys: Vec<Value> = clip
            .draw_order
            .iter()
            .map(|key| {
                let order = keyed_draw_order(&model.layers, &key.order);
                let offsets: Vec<Value> = model
                    .layers
                    .iter()
                    .enumerate()
                    .map(|(slot, layer)| {
                        let place = order.iter().position(|&s| s == slot).unwrap_or(slot);
                        json!({"slot": layer.name, "offset": place as i64 - slot as i64})
                    })
                    .collect();
                json!({"time": num(f64::from(key.time)), "offsets": offsets})
            })
            .collect();
        out.insert("drawOrder".into(), Value::Array(keys));
    }
    Value::Object(out)
}

/// A cubic Bezier piece in absolute coordinates: time and each value's four control points.
#[derive(Debug, Clone, Copy)]
struct Piece<const N: usize> {
    time: [f64; 4],
    value: [[f64; 4]; N],
}

fn round_f32(x: f64) -> f64 {
    f64::from(x as f32)
}

fn split4(p: [f64; 4]) -> ([f64; 4], [f64; 4]) {
    let m = |a: f64, b: f64| 0.5 * (a + b);
    let (p01, p12, p23) = (m(p[0], p[1]), m(p[1], p[2]), m(p[2], p[3]));
    let (p012, p123) = (m(p01, p12), m(p12, p23));
    let mid = m(p012, p123);
    let r = |v: [f64; 4]| v.map(round_f32);
    (r([p[0], p01, p012, mid]), r([mid, p123, p23, p[3]]))
}

impl<const N: usize> Piece<N> {
    fn split(&self) -> (Self, Self) {
        let (lt, rt) = split4(self.time);
        let mut left = Self {
            time: lt,
            value: self.value,
        };
        let mut right = Self {
            time: rt,
            value: self.value,
        };
        for ((l, r), v) in left
            .value
            .iter_mut()
            .zip(right.value.iter_mut())
            .zip(&self.value)
        {
            (*l, *r) = split4(*v);
        }
        (left, right)
    }

    /// The value Spine computes at `t`: 9 inner points by forward differences, then straight
    /// lines between them (as `CurveTimeline.setBezier` and `getBezierValue`).
    fn spine_value(&self, t: f64) -> [f64; N] {
        let mut out = [0.0; N];
        for (o, v) in out.iter_mut().zip(&self.value) {
            *o = spine_bezier(self.time, *v, t);
        }
        out
    }
}

/// Spine's piecewise-linear Bezier evaluation of one value.
pub(crate) fn spine_bezier(time: [f64; 4], value: [f64; 4], t: f64) -> f64 {
    let [time1, cx1, cx2, time2] = time;
    let [value1, cy1, cy2, value2] = value;
    let tmpx = (time1 - cx1 * 2.0 + cx2) * 0.03;
    let tmpy = (value1 - cy1 * 2.0 + cy2) * 0.03;
    let dddx = ((cx1 - cx2) * 3.0 - time1 + time2) * 0.006;
    let dddy = ((cy1 - cy2) * 3.0 - value1 + value2) * 0.006;
    let (mut ddx, mut ddy) = (tmpx * 2.0 + dddx, tmpy * 2.0 + dddy);
    let mut dx = (cx1 - time1) * 0.3 + tmpx + dddx * 0.166_666_67;
    let mut dy = (cy1 - value1) * 0.3 + tmpy + dddy * 0.166_666_67;
    let (mut x, mut y) = (time1 + dx, value1 + dy);
    let (mut px, mut py) = (time1, value1);
    for _ in 0..9 {
        let (cx, cy) = (round_f32(x), round_f32(y));
        if cx >= t {
            return if cx > px {
                py + (t - px) / (cx - px) * (cy - py)
            } else {
                cy
            };
        }
        (px, py) = (cx, cy);
        dx += ddx;
        dy += ddy;
        ddx += dddx;
        ddy += dddy;
        x += dx;
        y += dy;
    }
    if time2 > px {
        py + (t - px) / (time2 - px) * (value2 - py)
    } else {
        value2
    }
}

/// Splits `piece` until Spine's evaluation is within `tolerance` of sprite-rig's exact
/// curve between keys `a` and `b`; appends the pieces in time order.
fn refine<const N: usize>(
    piece: Piece<N>,
    a: &ExportKey<N>,
    b: &ExportKey<N>,
    tolerance: f64,
    depth: u32,
    out: &mut Vec<Piece<N>>,
) {
    let [t0, _, _, t1] = piece.time;
    let samples = 24;
    let within = (1..samples).all(|k| {
        let t = t0 + (t1 - t0) * f64::from(k) / f64::from(samples);
        let exact = a.exact(b, t);
        let spine = piece.spine_value(t);
        exact
            .iter()
            .zip(&spine)
            .all(|(e, s)| (e - s).abs() <= tolerance)
    });
    if within || depth >= MAX_SPLIT_DEPTH || (t1 - t0) < 1e-5 {
        out.push(piece);
        return;
    }
    let (left, right) = piece.split();
    refine(left, a, b, tolerance, depth + 1, out);
    refine(right, a, b, tolerance, depth + 1, out);
}

/// One Spine timeline (`rotate` with `value`, or `translate` / `scale` with `x`, `y`).
fn timeline<const N: usize>(keys: &[ExportKey<N>], fields: &[&str; N], tolerance: f64) -> Value {
    let mut out = Vec::new();
    let key_json = |time: f64, value: &[f64; N], curve: Option<Value>| {
        let mut m = Map::new();
        m.insert("time".into(), num(time));
        for (field, v) in fields.iter().zip(value) {
            m.insert((*field).into(), num(*v));
        }
        if let Some(curve) = curve {
            m.insert("curve".into(), curve);
        }
        Value::Object(m)
    };
    for (i, key) in keys.iter().enumerate() {
        let next = keys.get(i + 1);
        match (key.interpolation, next) {
            (Interpolation::Bezier([x1, y1, x2, y2]), Some(next)) => {
                let (t0, t1) = (f64::from(key.time), f64::from(next.time));
                let dt = t1 - t0;
                let mut value = [[0.0; 4]; N];
                for (v, (&a, &b)) in value.iter_mut().zip(key.value.iter().zip(&next.value)) {
                    let dv = b - a;
                    *v = [a, a + f64::from(y1) * dv, a + f64::from(y2) * dv, b].map(round_f32);
                }
                let piece = Piece {
                    time: [t0, t0 + f64::from(x1) * dt, t0 + f64::from(x2) * dt, t1].map(round_f32),
                    value,
                };
                let mut pieces = Vec::new();
                refine(piece, key, next, tolerance, 0, &mut pieces);
                for p in &pieces {
                    let start: [f64; N] = p.value.map(|v| v[0]);
                    let curve: Vec<Value> = p
                        .value
                        .iter()
                        .flat_map(|v| [num(p.time[1]), num(v[1]), num(p.time[2]), num(v[2])])
                        .collect();
                    out.push(key_json(p.time[0], &start, Some(Value::Array(curve))));
                }
            }
            (Interpolation::Stepped, Some(_)) => {
                out.push(key_json(
                    f64::from(key.time),
                    &key.value,
                    Some(json!("stepped")),
                ));
            }
            _ => out.push(key_json(f64::from(key.time), &key.value, None)),
        }
    }
    Value::Array(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spine_bezier_of_a_straight_curve_is_the_line() {
        let v = spine_bezier(
            [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0],
            [0.0, 10.0, 20.0, 30.0],
            0.55,
        );
        assert!((v - 16.5).abs() < 1e-4, "{v}");
    }
}
