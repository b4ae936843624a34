//! The mesh quality report in JS naming (camelCase, warnings as sentences).

use crate::mesh::MeshQuality;
use crate::outline::RegionKind;
use serde::Serialize;

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct DroppedJs {
    kind: &'static str,
    pixel_area: u64,
    bbox: crate::PixelRect,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct QualityJs {
    vertex_count: usize,
    triangle_count: usize,
    outline_vertex_count: usize,
    min_angle: f64,
    share_under_20_deg: f64,
    opaque_pixels_outside: u64,
    opaque_pixels_dropped: u64,
    transparent_pixels_inside: u64,
    iou: f64,
    outline_max_distance: f64,
    mask_loops: usize,
    mask_loops_kept: usize,
    mesh_loops: usize,
    dropped: Vec<DroppedJs>,
    min_edge_length: f64,
    edges_below_min_spacing: usize,
    refinement_complete: bool,
    warnings: Vec<String>,
}

impl From<&MeshQuality> for QualityJs {
    fn from(q: &MeshQuality) -> Self {
        Self {
            vertex_count: q.vertex_count,
            triangle_count: q.triangle_count,
            outline_vertex_count: q.outline_vertex_count,
            min_angle: q.min_angle_deg,
            share_under_20_deg: q.share_under_20_deg,
            opaque_pixels_outside: q.opaque_pixels_outside,
            opaque_pixels_dropped: q.opaque_pixels_dropped,
            transparent_pixels_inside: q.transparent_pixels_inside,
            iou: q.iou,
            outline_max_distance: q.outline_max_distance,
            mask_loops: q.mask_loops,
            mask_loops_kept: q.mask_loops_kept,
            mesh_loops: q.mesh_loops,
            dropped: q
                .dropped
                .iter()
                .map(|d| DroppedJs {
                    kind: match d.kind {
                        RegionKind::Island => "island",
                        RegionKind::Hole => "hole",
                    },
                    pixel_area: d.pixel_area,
                    bbox: d.bbox,
                })
                .collect(),
            min_edge_length: q.min_edge_length,
            edges_below_min_spacing: q.edges_below_min_spacing,
            refinement_complete: q.refinement_complete,
            warnings: q.warnings.iter().map(ToString::to_string).collect(),
        }
    }
}
