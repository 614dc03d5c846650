// polygon.h - COCO polygons and boxes to masks, exactly as pycocotools rasterises them, so that areas,
// IoUs and RLE strings agree with every tool built on it (ref: cocoapi common/maskApi.c rleFrPoly and
// rleFrBbox; coco.py annToRLE merges an object's polygons into one mask).
//
//   std::vector<double> tri = {1, 1, 9, 1, 5, 7};                // x0, y0, x1, y1, ...
//   aff::result<aff::rle> r = aff::rle_from_polygon(tri, 10, 10);  // height, width
//   aff::rle_area(r.value());                                      // 24, as pycocotools says
//   auto obj = aff::rle_from_polygons({tri, other}, 10, 10);       // one object, several polygons: union
//   auto box = aff::rle_from_bbox({2.25, 1.5, 5.5, 4.25}, 10, 12); // COCO [x, y, w, h]
//
// Conventions:
//  - Polygon vertices are COCO's CONTINUOUS coordinates: pixel (i, j) of geometry.h covers
//    [i, i+1) x [j, j+1), its centre is (i + 0.5, j + 0.5). The outline is closed implicitly (last
//    vertex back to the first); orientation does not matter; vertices may lie outside the image (the
//    mask is clipped to it).
//  - The rasterisation is pycocotools' own, not a textbook scan conversion: vertices are scaled by 5 and
//    rounded with (int)(5 v + 0.5) (C truncation, so negative values round toward zero), each edge is
//    walked one step of the 5x grid at a time along its longer axis with the other coordinate rounded
//    the same way (edges walked from their lower end, so both directions round alike), a column x gets
//    a boundary where the walk crosses 5x + 2.5 on the fine grid, the row is ceil((v + 0.5) / 5 - 0.5)
//    clamped to [0, H], and the boundaries become runs. In effect a pixel is inside when its centre
//    is, with pycocotools' rounding on the 1/5-pixel grid deciding the centres that lie on an edge.
//  - Holes cannot be written as polygons (every polygon adds area); masks with holes travel as RLE.
//  - Limits (invalid_argument): height and width positive with height * width < 2^32; a polygon needs
//    at least 3 points (6 numbers) and an even count; every coordinate must be finite and within
//    +-polygon_coord_limit (pycocotools' int arithmetic would overflow far beyond it). pycocotools
//    itself reads a first polygon of exactly 4 numbers as a box [x, y, w, h] (frPyObjects); we refuse
//    it instead, so that a truncated polygon is reported rather than silently turned into a box.
#pragma once

#include <vector>

#include "aff/rle.h"
#include "aff/status.h"

namespace aff {

// The largest |coordinate| a polygon or box may have, in pixels.
inline constexpr double polygon_coord_limit = 1e6;

// One polygon, x0, y0, x1, y1, ... (pycocotools rleFrPoly). The field of an error is "" (the caller
// names the polygon).
result<rle> rle_from_polygon(const std::vector<double>& xy, int height, int width);
// An object given as several polygons: the union of their masks (pycocotools frPyObjects + merge).
// An empty list is an error; errors name the polygon as "[i]" (or "[i][j]" for a coordinate).
result<rle> rle_from_polygons(const std::vector<std::vector<double>>& polygons, int height, int width);
// A COCO box [x, y, w, h] as the polygon (x, y) (x, y+h) (x+w, y+h) (x+w, y) (pycocotools rleFrBbox).
result<rle> rle_from_bbox(const coco_bbox& b, int height, int width);

}  // namespace aff
