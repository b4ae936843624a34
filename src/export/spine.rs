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
//! The atlas has one page, `NAME.png` ([`SpineExport::page`]): the image itself when every
//! layer uses one image, otherwise the images stacked top to bottom, 2 px apart. One region
//! per image, named after it; a mesh's `path` names its region when the layer's name is not
//! the region's. Spine's atlas reader takes any line with a `:` for a `key: value` field, so
//! in page and region names `:` and control characters become `_` and surrounding whitespace
//! is trimmed (a region that then has an earlier region's name gets `_2`, `_3`, ...). The
//! page's name is also a plain file name on every system (no path separator, no character
//! or device name Windows refuses).

use super::{
    keyed_draw_order, past_f32, rotation_keys, scale_keys, translation_keys, Channel, ExportError,
    ExportKey, ExportOptions, KeyBudget, Model, OutOfKeys,
};
use crate::animation::Interpolation;
use crate::json::{ToJson, Writer};
use crate::mask::RgbaImage;
use std::collections::{BTreeMap, HashSet};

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
    /// The atlas text (`NAME.atlas`), naming the page [`page`](Self::page).
    pub atlas: String,
    /// The atlas page, to be written as [`page`](Self::page).
    pub png: Vec<u8>,
    /// The file name the atlas gives its page: `NAME.png`, with every `:` and control
    /// character of `NAME` replaced by `_` and surrounding whitespace trimmed (Spine reads
    /// an atlas line with a `:` as a `key: value` field, and trims a page's name), and made
    /// a plain file name on every system: `/ \ < > " | ? *` replaced by `_`, dots trimmed
    /// from both ends, `skeleton` when nothing is left, a leading `_` before a Windows
    /// device name such as `CON` or `nul.txt`.
    pub page: String,
}

// The Spine JSON, as far as the export uses it (field names as Spine spells them, fields
// in the order written).

struct SpineJson {
    skeleton: SkeletonInfo,
    bones: Vec<SpineBone>,
    slots: Vec<SpineSlot>,
    skins: Vec<SpineSkin>,
    animations: BTreeMap<String, SpineAnimation>,
}

impl ToJson for SpineJson {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("skeleton", &self.skeleton)
                .field("bones", &self.bones)
                .field("slots", &self.slots)
                .field("skins", &self.skins)
                .field("animations", &self.animations);
        });
    }
}

struct SkeletonInfo {
    width: u32,
    height: u32,
}

impl ToJson for SkeletonInfo {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("hash", "")
                .field("spine", SPINE_VERSION)
                .field("x", &0.0f32)
                .field("y", &0.0f32)
                .field("width", &self.width)
                .field("height", &self.height)
                .field("images", "./")
                .field("audio", "");
        });
    }
}

struct SpineBone {
    name: String,
    parent: Option<String>,
    length: f32,
    x: f32,
    y: f32,
    rotation: f32,
}

impl ToJson for SpineBone {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("name", &self.name)
                .field_opt("parent", &self.parent)
                .field("length", &self.length)
                .field("x", &self.x)
                .field("y", &self.y)
                .field("rotation", &self.rotation)
                .field("scaleX", &1.0f32)
                .field("scaleY", &1.0f32);
        });
    }
}

struct SpineSlot {
    name: String,
    bone: String,
    attachment: Option<String>,
}

impl ToJson for SpineSlot {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("name", &self.name)
                .field("bone", &self.bone)
                .field_opt("attachment", &self.attachment);
        });
    }
}

struct SpineSkin {
    attachments: BTreeMap<String, BTreeMap<String, SpineMesh>>,
}

impl ToJson for SpineSkin {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("name", "default")
                .field("attachments", &self.attachments);
        });
    }
}

struct SpineMesh {
    path: Option<String>,
    uvs: Vec<f32>,
    triangles: Vec<u32>,
    vertices: Vec<Number>,
    hull: usize,
    edges: Vec<u64>,
    width: u32,
    height: u32,
}

impl ToJson for SpineMesh {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("type", "mesh")
                .field_opt("path", &self.path)
                .field("uvs", &self.uvs)
                .field("triangles", &self.triangles)
                .field("vertices", &self.vertices)
                .field("hull", &self.hull)
                .field("edges", &self.edges)
                .field("width", &self.width)
                .field("height", &self.height);
        });
    }
}

/// A number of the weighted vertex list: counts and bone indices are integers.
enum Number {
    Int(usize),
    Float(f32),
}

impl ToJson for Number {
    fn to_json(&self, w: &mut Writer) {
        match self {
            Number::Int(i) => i.to_json(w),
            Number::Float(x) => w.f32(*x),
        }
    }
}

#[derive(Default)]
struct SpineAnimation {
    bones: BTreeMap<String, Timelines>,
    draw_order: Vec<DrawOrderKey>,
}

impl ToJson for SpineAnimation {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field_unless(self.bones.is_empty(), "bones", &self.bones)
                .field_unless(self.draw_order.is_empty(), "drawOrder", &self.draw_order);
        });
    }
}

#[derive(Default)]
struct Timelines {
    rotate: Vec<TimelineKey>,
    translate: Vec<TimelineKey>,
    scale: Vec<TimelineKey>,
}

impl ToJson for Timelines {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field_unless(self.rotate.is_empty(), "rotate", &self.rotate)
                .field_unless(self.translate.is_empty(), "translate", &self.translate)
                .field_unless(self.scale.is_empty(), "scale", &self.scale);
        });
    }
}

struct TimelineKey {
    time: f32,
    value: Option<f32>,
    x: Option<f32>,
    y: Option<f32>,
    curve: Option<Curve>,
}

impl ToJson for TimelineKey {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("time", &self.time)
                .field_opt("value", &self.value)
                .field_opt("x", &self.x)
                .field_opt("y", &self.y)
                .field_opt("curve", &self.curve);
        });
    }
}

/// A key's curve: `"stepped"` or the Bezier control points.
enum Curve {
    Stepped,
    Bezier(Vec<f32>),
}

impl ToJson for Curve {
    fn to_json(&self, w: &mut Writer) {
        match self {
            Curve::Stepped => w.string("stepped"),
            Curve::Bezier(points) => w.array(points),
        }
    }
}

struct DrawOrderKey {
    time: f32,
    offsets: Vec<Offset>,
}

impl ToJson for DrawOrderKey {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("time", &self.time).field_unless(
                self.offsets.is_empty(),
                "offsets",
                &self.offsets,
            );
        });
    }
}

struct Offset {
    slot: String,
    offset: i64,
}

impl ToJson for Offset {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("slot", &self.slot).field("offset", &self.offset);
        });
    }
}

/// Exports `doc` as Spine JSON, atlas and page.
///
/// # Errors
/// [`ExportError::Document`] for a document that does not validate,
/// [`ExportError::NoImage`] / [`ExportError::NotEmbedded`] for a layer without embedded
/// pixels, [`ExportError::Image`] when the page cannot be built, [`ExportError::TooManyKeys`]
/// past [`super::MAX_EXPORT_KEYS`] timeline keys.
pub fn to_spine(
    doc: &crate::document::RigDocument,
    options: &ExportOptions,
) -> Result<SpineExport, ExportError> {
    let model = Model::new(doc)?;
    let (png, page_size, bounds) = atlas_page(&model)?;
    let regions = region_names(&model);
    let root_name = model
        .bones
        .first()
        .map(|b| b.name.clone())
        .unwrap_or_default();
    let bones = model
        .bones
        .iter()
        .map(|b| SpineBone {
            name: b.name.clone(),
            parent: b
                .parent
                .and_then(|p| model.bones.get(p))
                .map(|p| p.name.clone()),
            length: b.length as f32,
            x: b.x as f32,
            y: b.y as f32,
            rotation: b.rotation as f32,
        })
        .collect();
    let slots = model
        .layers
        .iter()
        .map(|l| SpineSlot {
            name: l.name.clone(),
            bone: root_name.clone(),
            attachment: l.visible.then(|| l.name.clone()),
        })
        .collect();
    let mut attachments = BTreeMap::new();
    for layer in &model.layers {
        let image = model.images.get(layer.image);
        let mut vertices = Vec::new();
        for (p, influences) in layer.positions_px.iter().zip(&layer.influences) {
            let world = model.to_export(*p);
            vertices.push(Number::Int(influences.len()));
            for &(bone, weight) in influences {
                let bind = model
                    .bones
                    .get(bone)
                    .map_or(world, |b| b.world.inverse().transform_point2(world));
                vertices.push(Number::Int(bone));
                vertices.push(Number::Float(bind.x as f32));
                vertices.push(Number::Float(bind.y as f32));
                vertices.push(Number::Float(weight));
            }
        }
        let (width, height) = image.map_or((0, 0), |i| (i.pixels.width(), i.pixels.height()));
        let region = regions.get(layer.image);
        let mesh = SpineMesh {
            path: region.filter(|r| **r != layer.name).cloned(),
            uvs: layer.uvs.iter().flatten().copied().collect(),
            triangles: layer.triangles.iter().flatten().copied().collect(),
            vertices,
            hull: layer.hull,
            edges: layer
                .edges
                .iter()
                .flatten()
                .map(|&v| u64::from(v) * 2)
                .collect(),
            width,
            height,
        };
        let mut by_name = BTreeMap::new();
        by_name.insert(layer.name.clone(), mesh);
        attachments.insert(layer.name.clone(), by_name);
    }
    // Inserted one by one: collecting into a `BTreeMap` sorts first, with its own copy of
    // the standard library's sort (docs/SIZE.md).
    let mut animations = BTreeMap::new();
    let mut budget = KeyBudget::new();
    for clip in &doc.clips {
        let exported = animation(&model, clip, options, &mut budget).map_err(|OutOfKeys| {
            ExportError::TooManyKeys {
                clip: clip.name.clone(),
            }
        })?;
        animations.insert(clip.name.clone(), exported);
    }
    let out = SpineJson {
        skeleton: SkeletonInfo {
            width: doc.width,
            height: doc.height,
        },
        bones,
        slots,
        skins: vec![SpineSkin { attachments }],
        animations,
    };
    // A number past the f32 range (an overshooting curve) would be written as `null`.
    let json = crate::json::to_string_finite(&out).ok_or_else(past_f32)?;
    let page = page_file_name(&options.name);
    let mut atlas = format!(
        "{page}\nsize: {},{}\nformat: RGBA8888\nfilter: Linear,Linear\nrepeat: none\npma: false\n",
        page_size.0, page_size.1
    );
    for (name, [x, y, w, h]) in regions.iter().zip(&bounds) {
        atlas.push_str(&format!("{name}\nbounds: {x},{y},{w},{h}\n"));
    }
    Ok(SpineExport {
        json,
        atlas,
        png,
        page,
    })
}

/// `name` as the name line of an atlas page or region: `:` (which makes a line a
/// `key: value` field) and control characters (line breaks among them) become `_`, and
/// surrounding whitespace, which Spine trims off a page name (JavaScript's `trim`, so the
/// byte order mark too), is trimmed.
fn atlas_line(name: &str) -> String {
    let safe: String = name
        .chars()
        .map(|c| if c == ':' || c.is_control() { '_' } else { c })
        .collect();
    safe.trim_matches(|c: char| c.is_whitespace() || c == '\u{feff}')
        .to_owned()
}

/// The page's file name for the export name `name`: [`atlas_line`], then a plain file name
/// on every system (it is written beside the atlas): `/ \ < > " | ? *` become `_`, dots
/// and whitespace are trimmed from both ends (no hidden file, no name Windows would
/// shorten), a name left empty is `skeleton`, and one whose part before the first dot is a
/// Windows device name (`CON`, `PRN`, `AUX`, `NUL`, `COM1`-`COM9`, `LPT1`-`LPT9`, any case)
/// gets a leading `_`; then `.png`.
fn page_file_name(name: &str) -> String {
    let safe: String = atlas_line(name)
        .chars()
        .map(|c| {
            if matches!(c, '/' | '\\' | '<' | '>' | '"' | '|' | '?' | '*') {
                '_'
            } else {
                c
            }
        })
        .collect();
    let safe = safe.trim_matches(|c: char| c == '.' || c.is_whitespace() || c == '\u{feff}');
    let stem = if safe.is_empty() { "skeleton" } else { safe };
    let device = stem.split('.').next().unwrap_or(stem).to_ascii_uppercase();
    let reserved = matches!(device.as_str(), "CON" | "PRN" | "AUX" | "NUL")
        || (device.len() == 4
            && (device.starts_with("COM") || device.starts_with("LPT"))
            && device
                .as_bytes()
                .get(3)
                .is_some_and(|d| (b'1'..=b'9').contains(d)));
    if reserved {
        format!("_{stem}.png")
    } else {
        format!("{stem}.png")
    }
}

/// The atlas region name of every image: its name made an atlas line ([`atlas_line`]),
/// `image` for one that is then blank (a blank line ends a page), and `_2`, `_3`, ... added
/// where an earlier image already has the name.
fn region_names(model: &Model<'_>) -> Vec<String> {
    let mut names: Vec<String> = Vec::with_capacity(model.images.len());
    let mut taken: HashSet<String> = HashSet::new();
    for image in &model.images {
        let mut base = atlas_line(&image.name);
        if base.is_empty() {
            base = "image".into();
        }
        let mut name = base.clone();
        let mut n = 2;
        while taken.contains(&name) {
            name = format!("{base}_{n}");
            n += 1;
        }
        taken.insert(name.clone());
        names.push(name);
    }
    names
}

/// The atlas page: PNG bytes, size, and the bounds of every image on it.
type Page = (Vec<u8>, (u32, u32), Vec<[u32; 4]>);

/// The page PNG, its size and the bounds of every image on it.
fn atlas_page(model: &Model<'_>) -> Result<Page, ExportError> {
    if let [only] = model.images.as_slice() {
        let (w, h) = (only.pixels.width(), only.pixels.height());
        return Ok((only.png.clone(), (w, h), vec![[0, 0, w, h]]));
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
        regions.push([0, y, image.pixels.width(), h]);
        y = y
            .checked_add(h + PAGE_PADDING)
            .ok_or_else(|| ExportError::TooLarge("atlas page".into()))?;
    }
    let height = y.saturating_sub(PAGE_PADDING).max(1);
    crate::limits::check_image_size(width, height)
        .map_err(|e| ExportError::TooLarge(e.to_string()))?;
    let mut rgba = vec![0u8; width as usize * height as usize * 4];
    for (image, [_, top, w, _]) in model.images.iter().zip(&regions) {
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

/// One clip's timelines and draw-order keys, every key taken from `budget`.
fn animation(
    model: &Model<'_>,
    clip: &crate::animation::Clip,
    options: &ExportOptions,
    budget: &mut KeyBudget,
) -> Result<SpineAnimation, OutOfKeys> {
    let mut out = SpineAnimation::default();
    for (name, track) in &clip.bones {
        let mut timelines = Timelines::default();
        if !track.rotate.is_empty() {
            let keys = rotation_keys(track, clip.duration);
            timelines.rotate = timeline(&keys, options.tolerance(Channel::Rotate), budget)?;
        }
        if !track.translate.is_empty() {
            let keys = translation_keys(&track.translate, clip.duration);
            timelines.translate = timeline(&keys, options.tolerance(Channel::Translate), budget)?;
        }
        if !track.scale.is_empty() {
            let keys = scale_keys(&track.scale, clip.duration);
            timelines.scale = timeline(&keys, options.tolerance(Channel::Scale), budget)?;
        }
        if !(timelines.rotate.is_empty()
            && timelines.translate.is_empty()
            && timelines.scale.is_empty())
        {
            out.bones.insert(name.clone(), timelines);
        }
    }
    budget.take(clip.draw_order.len())?;
    out.draw_order = clip
        .draw_order
        .iter()
        .map(|key| {
            let order = keyed_draw_order(&model.layers, &key.order);
            let offsets = model
                .layers
                .iter()
                .enumerate()
                .map(|(slot, layer)| {
                    let place = order.iter().position(|&s| s == slot).unwrap_or(slot);
                    Offset {
                        slot: layer.name.clone(),
                        offset: place as i64 - slot as i64,
                    }
                })
                .collect();
            DrawOrderKey {
                time: key.time,
                offsets,
            }
        })
        .collect();
    // Held to the clip's duration as the bone tracks are: Spine takes the last key of any
    // timeline as the animation's length, so a clip of draw-order keys only looped early.
    if let Some(last) = out.draw_order.last() {
        if last.time < clip.duration {
            budget.take(1)?;
            let offsets = last
                .offsets
                .iter()
                .map(|o| Offset {
                    slot: o.slot.clone(),
                    offset: o.offset,
                })
                .collect();
            out.draw_order.push(DrawOrderKey {
                time: clip.duration,
                offsets,
            });
        }
    }
    // A clip that keys nothing lasts its duration too: one draw-order key of the setup
    // order (no offsets) at its end.
    if out.bones.is_empty() && out.draw_order.is_empty() {
        budget.take(1)?;
        out.draw_order.push(DrawOrderKey {
            time: clip.duration,
            offsets: Vec::new(),
        });
    }
    Ok(out)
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
/// curve between keys `a` and `b`; appends the pieces in time order, each taken from
/// `budget`. Their start times (the keys written) increase strictly.
fn refine<const N: usize>(
    piece: Piece<N>,
    a: &ExportKey<N>,
    b: &ExportKey<N>,
    tolerance: f64,
    depth: u32,
    out: &mut Vec<Piece<N>>,
    budget: &mut KeyBudget,
) -> Result<(), OutOfKeys> {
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
    if !(within || depth >= MAX_SPLIT_DEPTH || (t1 - t0) < 1e-5) {
        let (left, right) = piece.split();
        // The middle time is rounded to f32: where the piece is about one f32 step long it
        // lands on an end, and a half of no time would be two keys at the same time.
        let mid = left.time[3];
        if mid > t0 && mid < t1 {
            refine(left, a, b, tolerance, depth + 1, out, budget)?;
            return refine(right, a, b, tolerance, depth + 1, out, budget);
        }
    }
    budget.take(1)?;
    out.push(piece);
    Ok(())
}

/// A timeline key: one value is `value` (rotate), two are `x`, `y` (translate, scale).
fn key<const N: usize>(time: f64, value: &[f64; N], curve: Option<Curve>) -> TimelineKey {
    let v = |i: usize| value.get(i).map(|&x| x as f32);
    let (value, x, y) = if N == 1 {
        (v(0), None, None)
    } else {
        (None, v(0), v(1))
    };
    TimelineKey {
        time: time as f32,
        value,
        x,
        y,
        curve,
    }
}

/// One Spine timeline's keys, each taken from `budget`.
fn timeline<const N: usize>(
    keys: &[ExportKey<N>],
    tolerance: f64,
    budget: &mut KeyBudget,
) -> Result<Vec<TimelineKey>, OutOfKeys> {
    let mut out = Vec::new();
    for (i, k) in keys.iter().enumerate() {
        let next = keys.get(i + 1);
        match (k.interpolation, next) {
            (Interpolation::Bezier([x1, y1, x2, y2]), Some(next)) => {
                let (t0, t1) = (f64::from(k.time), f64::from(next.time));
                let dt = t1 - t0;
                let mut value = [[0.0; 4]; N];
                for (v, (&a, &b)) in value.iter_mut().zip(k.value.iter().zip(&next.value)) {
                    let dv = b - a;
                    *v = [a, a + f64::from(y1) * dv, a + f64::from(y2) * dv, b].map(round_f32);
                }
                let piece = Piece {
                    time: [t0, t0 + f64::from(x1) * dt, t0 + f64::from(x2) * dt, t1].map(round_f32),
                    value,
                };
                let mut pieces = Vec::new();
                refine(piece, k, next, tolerance, 0, &mut pieces, budget)?;
                for p in &pieces {
                    let start: [f64; N] = p.value.map(|v| v[0]);
                    let curve = p
                        .value
                        .iter()
                        .flat_map(|v| [p.time[1], v[1], p.time[2], v[2]].map(|c| c as f32))
                        .collect();
                    out.push(key(p.time[0], &start, Some(Curve::Bezier(curve))));
                }
            }
            (Interpolation::Stepped, Some(_)) => {
                budget.take(1)?;
                out.push(key(f64::from(k.time), &k.value, Some(Curve::Stepped)));
            }
            _ => {
                budget.take(1)?;
                out.push(key(f64::from(k.time), &k.value, None));
            }
        }
    }
    Ok(out)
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

    #[test]
    fn every_timeline_key_and_bezier_piece_is_taken_from_the_export_budget() {
        let linear: Vec<ExportKey<1>> = (0..10u8)
            .map(|i| ExportKey {
                time: f32::from(i),
                value: [f64::from(i)],
                interpolation: Interpolation::Linear,
            })
            .collect();
        let count = |keys: &[ExportKey<1>], left: usize| {
            timeline(keys, 1e-3, &mut KeyBudget::with_limit(left)).map(|k| k.len())
        };
        assert_eq!(count(&linear, 10), Ok(10));
        assert_eq!(count(&linear, 9), Err(OutOfKeys));
        // A sharp curve is split into many pieces, each a key.
        let bezier = [
            ExportKey {
                time: 0.0,
                value: [0.0],
                interpolation: Interpolation::Bezier([0.9, 0.0, 0.1, 1.0]),
            },
            ExportKey {
                time: 1.0,
                value: [1000.0],
                interpolation: Interpolation::Linear,
            },
        ];
        let n = count(&bezier, usize::MAX).unwrap();
        assert!(n > 20, "{n} keys");
        assert_eq!(count(&bezier, n), Ok(n));
        assert_eq!(count(&bezier, n - 1), Err(OutOfKeys));
    }
}
