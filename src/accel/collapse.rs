//! The collapse of obvhs's binary BVH into snell's 8-wide one ([`WideBvh`]).
//!
//! obvhs builds a binary tree (PLOC, then reinsertion), one primitive per leaf. Its
//! own collapse into a compressed wide BVH keeps at most three primitives per leaf
//! (its leaf format has no room for more), and its cost model splits most leaves
//! further: on a 2,024-triangle mesh it made 1,299 leaves of 1.6 triangles, where
//! Embree's BVH8 has 520 of 3.9. A leaf of one triangle costs a ray the same 4-wide
//! test as a leaf of four, and a node visit besides.
//!
//! So snell collapses the binary tree itself, top down, the way Embree's wide
//! builders open their children: each wide node starts from a binary node's two
//! children and, while it has fewer than eight, replaces the child of largest surface
//! area by that child's own two children. A subtree of four triangles or fewer (one
//! 4-wide test) is never opened: it becomes a leaf. A subtree of five to eight
//! triangles becomes a leaf of two 4-wide tests, and one of up to three spheres or
//! cones a leaf of as many tests, unless the surface-area heuristic says its two
//! children in a node of their own cost less; in lanes a node has to spare, such
//! subtrees always open, as a lane costs nothing. Each child's box is the exact
//! union of its primitives' boxes.

use super::wide::{LeafTriangle, WIDTH, WideBvh};
use glam::Vec3A;
use obvhs::bvh2::Bvh2;

/// The most triangles in one 4-wide leaf test; a leaf holds one or two.
const MAX_TRIANGLES: usize = 4;

/// The most other primitives in one leaf: a plain leaf reference counts them in two
/// bits.
const MAX_OTHERS: usize = 3;

/// The cost of a node visit, in leaf tests (a 4-wide test of triangles, or the test
/// of one sphere or cone), for the surface-area heuristic that decides whether a
/// small subtree becomes one leaf. On the SPD scenes, 1 and 2 cost the same within
/// noise, 1 a little less.
const NODE_COST: f32 = 1.0;

/// A box as its two corners.
type Bounds = (Vec3A, Vec3A);

const EMPTY: Bounds = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);

fn union(a: Bounds, b: Bounds) -> Bounds {
    (a.0.min(b.0), a.1.max(b.1))
}

/// Half the surface area of a box (the order of areas is all that counts here).
fn area((lo, hi): Bounds) -> f32 {
    let e = (hi - lo).max(Vec3A::ZERO);
    e.x * e.y + e.y * e.z + e.z * e.x
}

/// Whether `count` primitives, `triangles` of them triangles, fit in one leaf.
fn fits(count: usize, triangles: usize) -> bool {
    count <= MAX_OTHERS || (count <= 2 * MAX_TRIANGLES && triangles == count)
}

/// What testing a leaf of `count` primitives, `triangles` of them triangles, costs:
/// its 4-wide tests, or its primitive tests.
fn tests(count: usize, triangles: usize) -> f32 {
    if triangles == count {
        count.div_ceil(MAX_TRIANGLES) as f32
    } else {
        count as f32
    }
}

/// The wide BVH over obvhs's binary `bvh`, and the order in which its leaves hold the
/// primitives: leaf references index positions in that order. `boxes` are the
/// primitives' boxes and `triangle` gives each primitive that is a triangle, both by
/// the primitive's index in obvhs's input.
pub fn collapse(bvh: &Bvh2, boxes: &[Bounds], triangle: &dyn Fn(usize) -> Option<LeafTriangle>) -> (WideBvh, Vec<u32>) {
    let nodes = &bvh.nodes;
    let mut out = WideBvh::default();
    let mut order = Vec::with_capacity(boxes.len());
    if nodes.is_empty() {
        return (out, order);
    }
    let is_triangle: Vec<bool> = (0..boxes.len()).map(|i| triangle(i).is_some()).collect();
    let prims_of = |i: usize| {
        let n = &nodes[i];
        &bvh.primitive_indices[n.first_index as usize..(n.first_index + n.prim_count) as usize]
    };
    // Each reachable binary node's primitives, triangles and box, children before
    // parents (an explicit stack: a chain of nested boxes can be thousands deep).
    let mut preorder = Vec::with_capacity(nodes.len());
    let mut stack = vec![0usize];
    while let Some(i) = stack.pop() {
        preorder.push(i);
        if nodes[i].prim_count == 0 {
            let l = nodes[i].first_index as usize;
            stack.extend([l, l + 1]);
        }
    }
    let mut count = vec![0usize; nodes.len()];
    let mut triangles = vec![0usize; nodes.len()];
    let mut bounds = vec![EMPTY; nodes.len()];
    for &i in preorder.iter().rev() {
        if nodes[i].prim_count == 0 {
            let l = nodes[i].first_index as usize;
            count[i] = count[l] + count[l + 1];
            triangles[i] = triangles[l] + triangles[l + 1];
            bounds[i] = union(bounds[l], bounds[l + 1]);
        } else {
            for &p in prims_of(i) {
                count[i] += 1;
                triangles[i] += usize::from(is_triangle[p as usize]);
                bounds[i] = union(bounds[i], boxes[p as usize]);
            }
        }
    }
    let leaf_sized = |i: usize| fits(count[i], triangles[i]);
    // A binary node of leaf size whose leaf would cost more than its two children in
    // a node of their own, by the surface-area heuristic: never four triangles or
    // fewer (one 4-wide test), but two blocks of triangles, or spheres and cones,
    // whose tests cost each.
    let splits = |i: usize| {
        if nodes[i].prim_count != 0 {
            return false;
        }
        let l = nodes[i].first_index as usize;
        let cost = |j: usize| tests(count[j], triangles[j]) * area(bounds[j]);
        cost(i) > NODE_COST * area(bounds[i]) + cost(l) + cost(l + 1)
    };
    let opens = |i: usize| nodes[i].prim_count == 0 && (!leaf_sized(i) || splits(i));
    // In lanes to spare, every leaf of more than one test opens: its children's tests
    // are then separate, and a lane of the node test costs nothing.
    let spares = |i: usize| nodes[i].prim_count == 0 && tests(count[i], triangles[i]) > 1.0;

    // Wide nodes to fill: the binary node each starts from, and its index.
    let root = out.add_node();
    let mut work = vec![(0usize, root)];
    let mut ids = Vec::new();
    while let Some((start, wide)) = work.pop() {
        let mut children: Vec<usize> = if opens(start) {
            let l = nodes[start].first_index as usize;
            vec![l, l + 1]
        } else {
            vec![start]
        };
        // First the subtrees that must open; then, in the lanes left, the small
        // subtrees of other primitives.
        for may_open in [&opens as &dyn Fn(usize) -> bool, &|i| opens(i) || spares(i)] {
            while children.len() < WIDTH {
                let widest = (0..children.len())
                    .filter(|&j| may_open(children[j]))
                    .max_by(|&a, &b| area(bounds[children[a]]).total_cmp(&area(bounds[children[b]])));
                let Some(j) = widest else { break };
                let l = nodes[children[j]].first_index as usize;
                children[j] = l;
                children.push(l + 1);
            }
        }
        for (lane, &c) in children.iter().enumerate() {
            let (reference, b) = if opens(c) {
                let node = out.add_node();
                work.push((c, node));
                (node, bounds[c])
            } else {
                // A subtree of leaf size, or a binary leaf of more primitives than
                // one leaf holds (obvhs's PLOC makes none): its primitives in order.
                ids.clear();
                let mut stack = vec![c];
                while let Some(i) = stack.pop() {
                    if nodes[i].prim_count == 0 {
                        let l = nodes[i].first_index as usize;
                        stack.extend([l + 1, l]);
                    } else {
                        ids.extend_from_slice(prims_of(i));
                    }
                }
                // Two blocks of triangles split where the binary tree does, if both
                // sides fit in one.
                let split = if nodes[c].prim_count == 0 {
                    count[nodes[c].first_index as usize]
                } else {
                    MAX_TRIANGLES
                };
                run(&mut out, &mut order, &ids, split, boxes, &is_triangle, triangle)
            };
            out.set_child(wide, lane, reference, b);
        }
    }
    (out, order)
}

/// The reference to a leaf of the primitives `ids`, appended to `order`, and their
/// box; a node of several leaves when they do not fit in one.
#[allow(clippy::too_many_arguments)]
fn run(
    out: &mut WideBvh,
    order: &mut Vec<u32>,
    ids: &[u32],
    split: usize,
    boxes: &[Bounds],
    is_triangle: &[bool],
    triangle: &dyn Fn(usize) -> Option<LeafTriangle>,
) -> (u32, Bounds) {
    let b = ids.iter().fold(EMPTY, |b, &p| union(b, boxes[p as usize]));
    let triangles = ids.iter().filter(|&&p| is_triangle[p as usize]).count();
    if fits(ids.len(), triangles) {
        let first = order.len() as u32;
        order.extend_from_slice(ids);
        return (out.leaf(first, ids, split, triangle), b);
    }
    let node = out.add_node();
    let part = ids.len().div_ceil(WIDTH).max(MAX_OTHERS);
    for (lane, chunk) in ids.chunks(part).enumerate() {
        let (reference, b) = run(out, order, chunk, MAX_TRIANGLES, boxes, is_triangle, triangle);
        out.set_child(node, lane, reference, b);
    }
    (node, b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::wide::Child;
    use obvhs::BvhBuildParams;
    use obvhs::aabb::Aabb;
    use obvhs::bvh2::node::Bvh2Node;
    use obvhs::ploc::PlocBuilder;

    /// The leaves' primitives (original indices, by leaf) and the tree's failures
    /// of the collapse's promises: each child's box the exact union of what is
    /// under it, leaves of at most four triangles or three others.
    fn leaves(bvh: &WideBvh, order: &[u32], boxes: &[Bounds], triangle: &[bool]) -> Vec<Vec<u32>> {
        let mut node_boxes = vec![EMPTY; 1];
        let mut child_boxes = Vec::new();
        let mut out = Vec::new();
        bvh.children(|node, b, child| {
            if node_boxes.len() <= node as usize {
                node_boxes.resize(node as usize + 1, EMPTY);
            }
            node_boxes[node as usize] = union(node_boxes[node as usize], b);
            match child {
                Child::Node(n) => child_boxes.push((n, b)),
                Child::Triangles { first, count } | Child::Others { first, count } => {
                    let ids = &order[first as usize..(first + count) as usize];
                    let all = ids.iter().all(|&i| triangle[i as usize]);
                    match child {
                        Child::Triangles { .. } => assert!(all && count <= 8, "{count} in a triangle leaf"),
                        _ => assert!(count <= 3 && !all, "{count} in a plain leaf (all triangles: {all})"),
                    }
                    let exact = ids.iter().fold(EMPTY, |u, &i| union(u, boxes[i as usize]));
                    assert_eq!(b, exact, "a leaf's box is not its primitives' union");
                    out.push(ids.to_vec());
                }
            }
        });
        for (n, b) in child_boxes {
            assert_eq!(b, node_boxes[n as usize], "a node's box is not its children's union");
        }
        out
    }

    /// A grid of `side` × `side` squares of two triangles each on z = 0, and
    /// `spheres` small boxes above it.
    fn scene(side: usize, spheres: usize) -> (Vec<Bounds>, Vec<bool>) {
        let mut boxes = Vec::new();
        for y in 0..side {
            for x in 0..side {
                let lo = Vec3A::new(x as f32, y as f32, 0.0);
                boxes.extend([(lo, lo + Vec3A::new(1.0, 1.0, 0.0)); 2]);
            }
        }
        let mut triangle = vec![true; boxes.len()];
        for i in 0..spheres {
            let m = side.max(5);
            let c = Vec3A::new((i * 7 % m) as f32, (i * 13 % m) as f32, 1.0 + (i % 5) as f32);
            boxes.push((c - 0.3, c + 0.3));
            triangle.push(false);
        }
        (boxes, triangle)
    }

    fn built(boxes: &[Bounds], triangle: &[bool]) -> (WideBvh, Vec<u32>) {
        let aabbs: Vec<Aabb> = boxes.iter().map(|&(lo, hi)| Aabb::new(lo, hi)).collect();
        let p = BvhBuildParams::medium_build();
        let bvh2 = PlocBuilder::with_capacity(aabbs.len()).build(
            p.ploc_search_distance,
            &aabbs,
            (0..aabbs.len() as u32).collect(),
            p.sort_precision,
            p.search_depth_threshold,
        );
        let tri = |i: usize| triangle[i].then_some(([Vec3A::ZERO; 3], Vec3A::Z, 0, 0));
        collapse(&bvh2, boxes, &tri)
    }

    #[test]
    fn every_primitive_lands_in_one_full_leaf_under_exact_boxes() {
        for (side, spheres) in [
            (0, 1),
            (0, 2),
            (0, 3),
            (0, 9),
            (1, 0),
            (1, 1),
            (2, 0),
            (32, 0),
            (32, 300),
            (0, 500),
        ] {
            let (boxes, triangle) = scene(side, spheres);
            let (bvh, order) = built(&boxes, &triangle);
            let mut seen: Vec<u32> = leaves(&bvh, &order, &boxes, &triangle).concat();
            seen.sort_unstable();
            assert_eq!(seen, (0..boxes.len() as u32).collect::<Vec<_>>(), "{side}, {spheres}");
            let mut sorted = order.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, seen, "the leaf order is not a permutation");
        }
        // Triangle leaves are filled: obvhs's own collapse averaged 1.6 triangles
        // per leaf on a 2,024-triangle mesh.
        let (boxes, triangle) = scene(32, 0);
        let (bvh, order) = built(&boxes, &triangle);
        let l = leaves(&bvh, &order, &boxes, &triangle);
        let mean = boxes.len() as f64 / l.len() as f64;
        assert!(mean >= 2.5, "{mean} triangles per leaf");
    }

    #[test]
    fn a_binary_leaf_of_many_primitives_is_split_into_leaves() {
        // obvhs's PLOC makes one primitive per leaf; a binary tree whose leaf holds
        // more than a leaf of snell's can must still be laid out whole.
        for n in [4usize, 5, 24, 25, 200] {
            let (boxes, triangle) = scene(0, n);
            let all = boxes.iter().fold(EMPTY, |u, &b| union(u, b));
            let bvh2 = Bvh2 {
                nodes: vec![Bvh2Node {
                    aabb: Aabb::new(all.0, all.1),
                    prim_count: n as u32,
                    first_index: 0,
                    ..Bvh2Node::default()
                }],
                primitive_indices: (0..n as u32).collect(),
                ..Bvh2::default()
            };
            let tri = |i: usize| triangle[i].then_some(([Vec3A::ZERO; 3], Vec3A::Z, 0, 0));
            let (bvh, order) = collapse(&bvh2, &boxes, &tri);
            let mut seen = leaves(&bvh, &order, &boxes, &triangle).concat();
            seen.sort_unstable();
            assert_eq!(seen, (0..n as u32).collect::<Vec<_>>());
        }
    }
}
