//! Convex pieces of a facet's visible region, split exactly by occluder edge lines.
//!
//! A piece is a convex polygon whose every vertex is a grid point or the crossing of two lines
//! from the facet's line table; a vertex is never computed from another computed vertex, so every
//! topological decision is one exact predicate of [`crate::predicates`].

use crate::predicates::{Line, P};

/// How a vertex is defined exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    Grid(P),
    /// Crossing of lines `.0` and `.1` of the line table.
    Meet(u32, u32),
}

/// A vertex: its exact definition, its `f64` position and the bound `eta` on that position's error.
/// 32 bytes: a grid point is not stored twice, since its coordinates (|c| ≤ 2^52,
/// [`crate::frame::GRID_BITS`]) are exact in `f64`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vertex {
    /// The lines of the table whose crossing this is; [`GRID`] in `a` for a grid point.
    a: u32,
    b: u32,
    pub x: f64,
    pub y: f64,
    pub eta: f64,
}

/// The first line of a grid vertex.
const GRID: u32 = u32::MAX;

impl Vertex {
    pub fn grid(p: P) -> Vertex {
        debug_assert!(p.iter().all(|c| c.unsigned_abs() <= 1 << 53));
        Vertex {
            a: GRID,
            b: 0,
            x: p[0] as f64,
            y: p[1] as f64,
            eta: 0.0,
        }
    }

    /// How the vertex is defined.
    #[inline]
    pub fn kind(&self) -> Kind {
        if self.a == GRID {
            Kind::Grid([self.x as i64, self.y as i64])
        } else {
            Kind::Meet(self.a, self.b)
        }
    }

    /// The crossing of lines a and b; a grid vertex when they share an end point (edges of
    /// one mesh meet at their shared corners), so that its position is exact and its sides
    /// are point predicates, which need no wide arithmetic when they are zero.
    fn meet(lines: &[Line], a: u32, b: u32) -> Vertex {
        let (la, lb) = (&lines[a as usize], &lines[b as usize]);
        if let Some(p) = la.shared_end(lb) {
            return Vertex::grid(p);
        }
        let ([x, y], eta) = la.meet_f64(lb);
        Vertex { a, b, x, y, eta }
    }

    /// Exact side of this vertex relative to line `l` of the table.
    #[inline]
    pub fn side(&self, lines: &[Line], l: u32) -> i32 {
        let line = &lines[l as usize];
        match self.kind() {
            Kind::Grid(p) => line.side_of_point(p),
            Kind::Meet(a, b) => {
                if a == l || b == l {
                    0
                } else if let Some(s) = line.side_of_near(self.x, self.y, self.eta) {
                    s
                } else {
                    line.side_of_meet(&lines[a as usize], &lines[b as usize])
                }
            }
        }
    }
}

/// A convex polygon, counter-clockwise: `verts[k]` starts the edge on line `edges[k]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Piece {
    pub verts: smallvec::SmallVec<[Vertex; 6]>,
    pub edges: smallvec::SmallVec<[u32; 6]>,
}

impl Piece {
    /// The triangle (a, b, c) (counter-clockwise), whose edge lines are `l0 = ab`, `l1 = bc`,
    /// `l2 = ca` in the table.
    pub fn triangle(p: [P; 3], l: [u32; 3]) -> Piece {
        Piece {
            verts: p.iter().map(|&q| Vertex::grid(q)).collect(),
            edges: smallvec::SmallVec::from_slice(&l),
        }
    }

    /// Area (grid units²) and a bound on its error from the `f64` evaluation.
    pub fn area(&self) -> (f64, f64) {
        let v = &self.verts;
        let n = v.len();
        let (ox, oy) = (v[0].x, v[0].y);
        let mut twice = 0.0;
        let mut mag = 0.0;
        let mut pos_err = 0.0;
        for k in 1..n - 1 {
            let (ax, ay) = (v[k].x - ox, v[k].y - oy);
            let (bx, by) = (v[k + 1].x - ox, v[k + 1].y - oy);
            twice += ax * by - ay * bx;
            mag += (ax * by).abs() + (ay * bx).abs();
        }
        // Moving vertex k by eta changes the area by at most eta·|v(k+1) − v(k−1)| / 2 · √2.
        for k in 0..n {
            let a = &v[(k + n - 1) % n];
            let b = &v[(k + 1) % n];
            let chord = (b.x - a.x).abs() + (b.y - a.y).abs();
            pos_err += v[k].eta * chord;
        }
        // Subtractions (ε/2 each, two levels) and the products and the sum: 4ε·mag covers them.
        let err = 2.0 * f64::EPSILON * mag + pos_err;
        (0.5 * twice, err)
    }

    /// Perimeter in the L1 norm (|Δx| + |Δy| per edge), grid units; pads each vertex by its
    /// position error.
    pub fn perimeter_l1(&self) -> f64 {
        let v = &self.verts;
        let n = v.len();
        (0..n)
            .map(|k| {
                let b = &v[(k + 1) % n];
                (b.x - v[k].x).abs() + (b.y - v[k].y).abs() + 2.0 * (v[k].eta + b.eta)
            })
            .sum()
    }

    /// Split by line `l`, with `sides[k]` the side of vertex k of line `l`: the part right of
    /// it (outside an occluder whose edge it is) and the part left of it. Which of them have
    /// positive area is returned; only when both do are they written, into `right` and `left`
    /// (cleared first), and otherwise the piece itself is the one part. `tag` hears, vertex by
    /// vertex, what the left part is made of: `Some(k)` for this piece's vertex k, `None` for a
    /// crossing made by the split.
    pub fn split_into(
        &self,
        lines: &[Line],
        l: u32,
        sides: &[i32],
        mut tag: impl FnMut(Option<usize>),
        right: &mut Piece,
        left: &mut Piece,
    ) -> Split {
        let n = self.verts.len();
        let any_pos = sides.iter().any(|&s| s > 0);
        let any_neg = sides.iter().any(|&s| s < 0);
        match (any_neg, any_pos) {
            (false, false) => Split::Neither,
            (true, false) => Split::Right,
            (false, true) => {
                (0..n).for_each(|k| tag(Some(k)));
                Split::Left
            }
            (true, true) => {
                right.clear();
                left.clear();
                for k in 0..n {
                    let v = self.verts[k];
                    let e = self.edges[k];
                    let (s0, s1) = (sides[k], sides[(k + 1) % n]);
                    // The left part keeps s ≥ 0; along the clip line it runs from the exit to
                    // the entry. The right part mirrors it.
                    let kept = left.verts.len();
                    push_side(left, v, e, s0, s1, l, lines, 1);
                    push_side(right, v, e, s0, s1, l, lines, -1);
                    // What push_side added to the left part: this vertex when s0 ≥ 0, then a
                    // crossing when the edge changes side.
                    let own = s0 >= 0;
                    if own {
                        tag(Some(k));
                    }
                    if left.verts.len() - kept > own as usize {
                        tag(None);
                    }
                }
                Split::Both
            }
        }
    }

    fn clear(&mut self) {
        self.verts.clear();
        self.edges.clear();
    }
}

/// Where a piece lies against a line ([`Piece::split_into`]): on neither side with positive
/// area, wholly right of it, wholly left, or across it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Split {
    Neither,
    Right,
    Left,
    Both,
}

#[allow(clippy::too_many_arguments)]
#[inline]
fn push_side(
    out: &mut Piece,
    v: Vertex,
    e: u32,
    s0: i32,
    s1: i32,
    l: u32,
    lines: &[Line],
    keep: i32,
) {
    let (s0, s1) = (s0 * keep, s1 * keep);
    if s0 >= 0 {
        // Leaving the kept side from a vertex on the line: the kept boundary follows the line.
        let edge = if s0 == 0 && s1 < 0 { l } else { e };
        out.verts.push(v);
        out.edges.push(edge);
    }
    if (s0 > 0 && s1 < 0) || (s0 < 0 && s1 > 0) {
        let x = Vertex::meet(lines, e, l);
        out.verts.push(x);
        out.edges.push(if s0 > 0 { l } else { e });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Splits by line l, the sides found here: each part, `None` without area.
    fn split(piece: Piece, lines: &[Line], l: u32) -> (Option<Piece>, Option<Piece>) {
        let sides: Vec<i32> = piece.verts.iter().map(|v| v.side(lines, l)).collect();
        let (mut right, mut left) = (Piece::default(), Piece::default());
        match piece.split_into(lines, l, &sides, |_| {}, &mut right, &mut left) {
            Split::Neither => (None, None),
            Split::Right => (Some(piece), None),
            Split::Left => (None, Some(piece)),
            Split::Both => (Some(right), Some(left)),
        }
    }

    fn square_table() -> (Vec<Line>, Piece) {
        let p: [P; 4] = [[0, 0], [4, 0], [4, 4], [0, 4]];
        let lines: Vec<Line> = (0..4)
            .map(|k| Line::through(p[k], p[(k + 1) % 4]))
            .collect();
        let piece = Piece {
            verts: p.iter().map(|&q| Vertex::grid(q)).collect(),
            edges: smallvec::smallvec![0, 1, 2, 3],
        };
        (lines, piece)
    }

    #[test]
    fn split_through_the_middle() {
        let (mut lines, sq) = square_table();
        lines.push(Line::through([2, -1], [2, 5])); // upward at x = 2: left is x < 2
        let (r, l) = split(sq.clone(), &lines, 4);
        let (ra, _) = r.unwrap().area();
        let (la, _) = l.unwrap().area();
        assert_eq!((ra, la), (8.0, 8.0));
    }

    #[test]
    fn a_known_split_tags_the_left_part_by_where_its_vertices_come_from() {
        let (mut lines, sq) = square_table();
        lines.push(Line::through([-1, 3], [5, 1])); // oblique, crossing edges 1 and 3
        lines.push(Line::through([0, 0], [4, 4])); // the diagonal, through two corners

        // The parts' buffers are reused, as the cut reuses them: each split clears them.
        let (mut right, mut left) = (Piece::default(), Piece::default());
        for l in [4, 5] {
            let sides: Vec<i32> = sq.verts.iter().map(|v| v.side(&lines, l)).collect();
            let mut tags = vec![];
            let split = sq.split_into(&lines, l, &sides, |t| tags.push(t), &mut right, &mut left);
            assert_eq!(split, Split::Both);
            assert_eq!(right.area().0 + left.area().0, 16.0);
            assert_eq!(tags.len(), left.verts.len());
            for (v, t) in left.verts.iter().zip(&tags) {
                match t {
                    Some(k) => assert_eq!(*v, sq.verts[*k]),
                    None => assert!(!sq.verts.contains(v), "{v:?} is new"),
                }
            }
            let made = tags.iter().filter(|t| t.is_none()).count();
            assert_eq!(made, if l == 4 { 2 } else { 0 });
        }
    }

    #[test]
    fn split_through_vertices_and_along_edges() {
        let (mut lines, sq) = square_table();
        lines.push(Line::through([0, 0], [4, 4])); // the diagonal through two vertices
        lines.push(Line::through([4, -3], [4, 9])); // along the right edge
        let (r, l) = split(sq.clone(), &lines, 4);
        let (r, l) = (r.unwrap(), l.unwrap());
        assert_eq!((r.area().0, l.area().0), (8.0, 8.0));
        assert_eq!((r.verts.len(), l.verts.len()), (3, 3));
        let (r2, l2) = split(sq.clone(), &lines, 5);
        assert!(r2.is_none());
        assert_eq!(l2.unwrap(), sq);
    }

    #[test]
    fn crossing_at_a_shared_end_is_a_grid_vertex() {
        let (mut lines, sq) = square_table();
        // Two occluder edges that meet at (2, 2), inside the square: the piece left of both
        // (x > 2 and x + y > 4) has that corner, made from the shared end, exactly.
        lines.push(Line::through([2, 2], [2, -1]));
        lines.push(Line::through([-1, 5], [2, 2]));
        let (_, l) = split(sq, &lines, 4);
        let (_, l) = split(l.unwrap(), &lines, 5);
        let l = l.unwrap();
        assert_eq!(l.area().0, 6.0);
        let corner = l.verts.iter().find(|v| (v.x, v.y) == (2.0, 2.0)).unwrap();
        assert_eq!((corner.kind(), corner.eta), (Kind::Grid([2, 2]), 0.0));
        // A crossing away from the ends stays a crossing.
        assert!(l.verts.iter().any(|v| matches!(v.kind(), Kind::Meet(..))));
    }

    #[test]
    fn split_creates_crossings_on_further_lines() {
        let (mut lines, sq) = square_table();
        lines.push(Line::through([-1, 1], [5, 3])); // oblique
        lines.push(Line::through([1, 5], [3, -1])); // another oblique
        let (_, l) = split(sq.clone(), &lines, 4);
        let (r2, l2) = split(l.unwrap(), &lines, 5);
        let total = r2.unwrap().area().0 + l2.unwrap().area().0;
        let (_, l_only) = split(sq.clone(), &lines, 4);
        assert!((total - l_only.unwrap().area().0).abs() < 1e-12);
    }
}
