//! The collapse of obvhs's binary BVH into snell's 8-wide one ([`WideBvh`]).
//!
//! obvhs builds a binary tree (PLOC, then reinsertion), one primitive per leaf. Its
//! own collapse into a compressed wide BVH keeps at most three primitives per leaf
//! (its leaf format has no room for more), and its cost model splits most leaves
//! further: on a 2,024-triangle mesh it made 1,299 leaves of 1.6 triangles, where
//! Embree's BVH8 has 520 of 3.9. A leaf of one triangle costs a ray the same 4-wide
//! test as a leaf of four, and a node visit besides.
//!
//! So snell collapses the binary tree itself, choosing by the surface-area heuristic
//! which binary nodes become wide nodes, which become leaves, and which are opened
//! into the lanes of the wide node above them. The choice is the optimal one for the
//! binary tree obvhs built, found bottom up as in Ylitie, Karras and Laine, "Efficient
//! Incoherent Ray Traversal on GPUs Through Compressed Wide BVHs" (HPG 2017), §4.1:
//! for every binary node and every i from 1 to 8, the least cost of its subtree laid
//! out as at most i children of one wide node. A leaf holds up to four triangles (one
//! 4-wide test), five to eight (two), two or three plain spheres (one 4-wide test,
//! a [`super::wide::SphereLeaf`]), or up to three other primitives (a test each);
//! a leaf costs its tests, a wide node [`NODE_COST`], each weighted by its box's
//! surface area. Each child's box is the exact union of its primitives' boxes.
//!
//! (It replaced a greedy collapse, top down as Embree's wide builders open their
//! children: the child of largest area opened until a node held eight. The optimal
//! one visits up to 11% fewer nodes on the SPD scenes; docs/benchmarks.md.)

use super::wide::{LeafSphere, LeafTriangle, WIDTH, WideBvh};
use glam::Vec3A;
use obvhs::bvh2::Bvh2;

/// The most triangles in one 4-wide leaf test; a leaf holds one or two.
const MAX_TRIANGLES: usize = 4;

/// The most other primitives in one leaf: a plain leaf reference counts them in two
/// bits.
const MAX_OTHERS: usize = 3;

/// The cost of a node visit, in leaf tests (a 4-wide test of triangles, or the test
/// of one sphere or cone), for the surface-area heuristic of the collapse. At 1 the
/// trees had more nodes and fewer tests, and teapot traced 1.07× slower than with the
/// greedy collapse before; at 2 none is slower beyond noise (docs/benchmarks.md).
const NODE_COST: f32 = 2.0;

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

/// What testing a leaf of `count` primitives, `triangles` of them triangles and
/// `balls` plain spheres, costs: its 4-wide tests (of triangles, or of two or three
/// spheres), or its primitive tests. (Spheres costed one test each stayed in leaves
/// of their own, such as mount's four glass spheres, which touch, each tested by the
/// scalar test through the walk's visitor.)
fn tests(count: usize, triangles: usize, balls: usize) -> f32 {
    if triangles == count {
        count.div_ceil(MAX_TRIANGLES) as f32
    } else if balls == count && count >= 2 {
        1.0
    } else {
        count as f32
    }
}

/// The wide BVH over obvhs's binary `bvh`, and the order in which its leaves hold the
/// primitives: leaf references index positions in that order. `boxes` are the
/// primitives' boxes and `triangle` gives each primitive that is a triangle, both by
/// the primitive's index in obvhs's input.
pub fn collapse(
    bvh: &Bvh2,
    boxes: &[Bounds],
    triangle: &dyn Fn(usize) -> Option<LeafTriangle>,
    sphere: &dyn Fn(usize) -> Option<LeafSphere>,
) -> (WideBvh, Vec<u32>) {
    let nodes = &bvh.nodes;
    let mut out = WideBvh::default();
    let mut order = Vec::with_capacity(boxes.len());
    if nodes.is_empty() {
        return (out, order);
    }
    let is_triangle: Vec<bool> = (0..boxes.len()).map(|i| triangle(i).is_some()).collect();
    let is_ball: Vec<bool> = (0..boxes.len()).map(|i| sphere(i).is_some()).collect();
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
    let mut balls = vec![0usize; nodes.len()];
    let mut bounds = vec![EMPTY; nodes.len()];
    for &i in preorder.iter().rev() {
        if nodes[i].prim_count == 0 {
            let l = nodes[i].first_index as usize;
            count[i] = count[l] + count[l + 1];
            triangles[i] = triangles[l] + triangles[l + 1];
            balls[i] = balls[l] + balls[l + 1];
            bounds[i] = union(bounds[l], bounds[l + 1]);
        } else {
            for &p in prims_of(i) {
                count[i] += 1;
                triangles[i] += usize::from(is_triangle[p as usize]);
                balls[i] += usize::from(is_ball[p as usize]);
                bounds[i] = union(bounds[i], boxes[p as usize]);
            }
        }
    }
    let plan = Plan::new(bvh, &preorder, &count, (&triangles, &balls), &bounds);

    // Wide nodes to fill: the binary node each starts from, and its index. The root
    // is one even when the whole tree fits in a leaf.
    let root = out.add_node();
    let mut work = vec![(0usize, root)];
    let mut ids = Vec::new();
    let mut children = Vec::with_capacity(WIDTH);
    while let Some((start, wide)) = work.pop() {
        children.clear();
        // (Every wide node but the root is made of a binary node the plan opens.)
        if start != 0 || plan.root_opens {
            plan.opened(bvh, start, WIDTH, &mut children);
        } else {
            children.push(start);
        }
        for (lane, &c) in children.iter().enumerate() {
            let (reference, b) = if plan.opens(c) {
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
                run(&mut out, &mut order, &ids, split, boxes, &is_triangle, triangle, sphere)
            };
            out.set_child(wide, lane, reference, b);
        }
    }
    (out, order)
}

/// The optimal collapse of a binary tree: for each binary node, whether it becomes a
/// wide node or a leaf when it is one child of a wide node, and how its subtree
/// fills i lanes.
struct Plan {
    /// Whether the binary node, as one child, is a wide node (else a leaf).
    node: Vec<bool>,
    /// By binary node and i = 2..8 (index i − 2): k, for k of the i lanes to its left
    /// child's subtree and i − k to its right child's, when the two are opened there.
    split: Vec<[u8; WIDTH - 1]>,
    /// Bit i − 2: i lanes are no better used than i − 1 (the subtree takes fewer).
    fewer: Vec<u8>,
    /// Whether the root's wide node holds its two children's subtrees opened, rather
    /// than one leaf of everything (the root is a node either way).
    root_opens: bool,
}

impl Plan {
    /// The plan for `bvh`; `preorder` lists its reachable nodes parents first, and
    /// `count`, `triangles`, `balls` (plain spheres) and `bounds` are by binary node.
    fn new(
        bvh: &Bvh2,
        preorder: &[usize],
        count: &[usize],
        (triangles, balls): (&[usize], &[usize]),
        bounds: &[Bounds],
    ) -> Plan {
        let nodes = &bvh.nodes;
        let n = nodes.len();
        let mut plan = Plan {
            node: vec![false; n],
            split: vec![[0; WIDTH - 1]; n],
            fewer: vec![0; n],
            root_opens: false,
        };
        // cost[i][j − 1]: the least cost of node i's subtree in at most j lanes.
        let mut cost = vec![[f32::INFINITY; WIDTH]; n];
        for &i in preorder.iter().rev() {
            let a = area(bounds[i]);
            // (A binary leaf of more primitives than a leaf holds, which obvhs's PLOC
            // makes none of, becomes a node of leaves: costed as a leaf.)
            let leaf = if nodes[i].prim_count != 0 || fits(count[i], triangles[i]) {
                tests(count[i], triangles[i], balls[i]) * a
            } else {
                f32::INFINITY
            };
            if nodes[i].prim_count != 0 {
                cost[i] = [leaf; WIDTH];
                continue;
            }
            let (l, r) = (nodes[i].first_index as usize, nodes[i].first_index as usize + 1);
            // Both children opened into j lanes, split as well as they can be.
            let mut opened = [f32::INFINITY; WIDTH + 1];
            for j in 2..=WIDTH {
                for k in 1..j {
                    let c = cost[l][k - 1] + cost[r][j - k - 1];
                    if c < opened[j] {
                        opened[j] = c;
                        plan.split[i][j - 2] = k as u8;
                    }
                }
            }
            let inner = NODE_COST * a + opened[WIDTH];
            plan.node[i] = inner < leaf;
            if i == 0 {
                plan.root_opens = opened[WIDTH] < leaf;
            }
            cost[i][0] = inner.min(leaf);
            for j in 2..=WIDTH {
                if cost[i][j - 2] <= opened[j] {
                    cost[i][j - 1] = cost[i][j - 2];
                    plan.fewer[i] |= 1 << (j - 2);
                } else {
                    cost[i][j - 1] = opened[j];
                }
            }
        }
        plan
    }

    /// Whether binary node `i`, as a child, is a wide node of its own.
    fn opens(&self, i: usize) -> bool {
        self.node[i]
    }

    /// Inner node `i`'s two children's subtrees in at most `j` ≥ 2 lanes: with `j`
    /// of [`WIDTH`], the children of the wide node made of `i`.
    fn opened(&self, bvh: &Bvh2, i: usize, j: usize, out: &mut Vec<usize>) {
        let l = bvh.nodes[i].first_index as usize;
        let k = self.split[i][j - 2] as usize;
        self.within(bvh, l, k, out);
        self.within(bvh, l + 1, j - k, out);
    }

    /// Node `i`'s subtree in at most `j` lanes: itself in one, or opened.
    fn within(&self, bvh: &Bvh2, i: usize, mut j: usize, out: &mut Vec<usize>) {
        if bvh.nodes[i].prim_count != 0 {
            out.push(i);
            return;
        }
        while j >= 2 && self.fewer[i] & (1 << (j - 2)) != 0 {
            j -= 1;
        }
        if j == 1 {
            out.push(i);
        } else {
            self.opened(bvh, i, j, out);
        }
    }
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
    sphere: &dyn Fn(usize) -> Option<LeafSphere>,
) -> (u32, Bounds) {
    let b = ids.iter().fold(EMPTY, |b, &p| union(b, boxes[p as usize]));
    let triangles = ids.iter().filter(|&&p| is_triangle[p as usize]).count();
    if fits(ids.len(), triangles) {
        let first = order.len() as u32;
        order.extend_from_slice(ids);
        return (out.leaf(first, ids, split, triangle, sphere), b);
    }
    let node = out.add_node();
    let part = ids.len().div_ceil(WIDTH).max(MAX_OTHERS);
    for (lane, chunk) in ids.chunks(part).enumerate() {
        let (reference, b) = run(out, order, chunk, MAX_TRIANGLES, boxes, is_triangle, triangle, sphere);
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

    /// obvhs's binary tree over `boxes`, as snell's build makes it (before reinsertion).
    fn binary(boxes: &[Bounds]) -> Bvh2 {
        let aabbs: Vec<Aabb> = boxes.iter().map(|&(lo, hi)| Aabb::new(lo, hi)).collect();
        let p = BvhBuildParams::medium_build();
        PlocBuilder::with_capacity(aabbs.len()).build(
            p.ploc_search_distance,
            &aabbs,
            (0..aabbs.len() as u32).collect(),
            p.sort_precision,
            p.search_depth_threshold,
        )
    }

    fn built(boxes: &[Bounds], triangle: &[bool]) -> (WideBvh, Vec<u32>) {
        let tri = |i: usize| triangle[i].then_some(([Vec3A::ZERO; 3], Vec3A::Z, 0, 0));
        collapse(&binary(boxes), boxes, &tri, &|_| None)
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

    /// The surface-area cost of a wide tree as the collapse counts it: each node's
    /// box area times [`NODE_COST`], each leaf's times its tests.
    fn wide_cost(bvh: &WideBvh, order: &[u32], triangle: &[bool], ball: &[bool]) -> f64 {
        let mut node_boxes = vec![EMPTY; 1];
        let mut leaves = 0.0;
        bvh.children(|node, b, child| {
            if node_boxes.len() <= node as usize {
                node_boxes.resize(node as usize + 1, EMPTY);
            }
            node_boxes[node as usize] = union(node_boxes[node as usize], b);
            if let Child::Triangles { first, count } | Child::Others { first, count } = child {
                let ids = &order[first as usize..(first + count) as usize];
                let t = ids.iter().filter(|&&i| triangle[i as usize]).count();
                let s = ids.iter().filter(|&&i| ball[i as usize]).count();
                leaves += f64::from(tests(count as usize, t, s) * area(b));
            }
        });
        leaves + node_boxes.iter().map(|&b| f64::from(NODE_COST * area(b))).sum::<f64>()
    }

    /// The least cost of any layout of `bvh2` into wide nodes, by trying them all:
    /// every set of at most eight nodes that covers a subtree's leaves once (a cut)
    /// as a wide node's children, each child a leaf or a wide node of its own.
    fn cheapest(bvh2: &Bvh2, boxes: &[Bounds], triangle: &[bool], ball: &[bool]) -> f64 {
        let nodes = &bvh2.nodes;
        let prims = |i: usize| -> Vec<u32> {
            let mut out = Vec::new();
            let mut stack = vec![i];
            while let Some(j) = stack.pop() {
                let n = &nodes[j];
                if n.prim_count == 0 {
                    stack.extend([n.first_index as usize, n.first_index as usize + 1]);
                } else {
                    out.extend_from_slice(
                        &bvh2.primitive_indices[n.first_index as usize..(n.first_index + n.prim_count) as usize],
                    );
                }
            }
            out
        };
        let a = |i: usize| f64::from(area(prims(i).iter().fold(EMPTY, |u, &p| union(u, boxes[p as usize]))));
        let leaf = |i: usize| {
            let p = prims(i);
            let t = p.iter().filter(|&&q| triangle[q as usize]).count();
            let s = p.iter().filter(|&&q| ball[q as usize]).count();
            (fits(p.len(), t) || nodes[i].prim_count != 0).then(|| f64::from(tests(p.len(), t, s)) * a(i))
        };
        fn cuts(nodes: &[obvhs::bvh2::node::Bvh2Node], i: usize) -> Vec<Vec<usize>> {
            let mut out = vec![vec![i]];
            if nodes[i].prim_count == 0 {
                let l = nodes[i].first_index as usize;
                for x in cuts(nodes, l) {
                    for y in cuts(nodes, l + 1) {
                        if x.len() + y.len() <= WIDTH {
                            out.push([x.clone(), y].concat());
                        }
                    }
                }
            }
            out
        }
        // The children of an inner node opened: the cheapest cut of each side.
        fn opened(nodes: &[obvhs::bvh2::node::Bvh2Node], i: usize, child: &dyn Fn(usize) -> f64) -> f64 {
            let l = nodes[i].first_index as usize;
            let mut best = f64::INFINITY;
            for x in cuts(nodes, l) {
                for y in cuts(nodes, l + 1) {
                    if x.len() + y.len() <= WIDTH {
                        best = best.min(x.iter().chain(&y).map(|&c| child(c)).sum());
                    }
                }
            }
            best
        }
        fn as_child(
            nodes: &[obvhs::bvh2::node::Bvh2Node],
            i: usize,
            leaf: &dyn Fn(usize) -> Option<f64>,
            a: &dyn Fn(usize) -> f64,
        ) -> f64 {
            let as_leaf = leaf(i).unwrap_or(f64::INFINITY);
            if nodes[i].prim_count != 0 {
                return as_leaf;
            }
            let node = f64::from(NODE_COST) * a(i) + opened(nodes, i, &|c| as_child(nodes, c, leaf, a));
            as_leaf.min(node)
        }
        let root_leaf = leaf(0).unwrap_or(f64::INFINITY);
        let inside = if nodes[0].prim_count == 0 {
            root_leaf.min(opened(nodes, 0, &|c| as_child(nodes, c, &leaf, &a)))
        } else {
            root_leaf
        };
        f64::from(NODE_COST) * a(0) + inside
    }

    #[test]
    fn the_collapse_is_the_cheapest_layout_of_the_binary_tree() {
        // The last three: boxes packed 0.05 apart, as mount's glass spheres are, which
        // leaves of two or three plain spheres suit.
        let cases = [(0, 1), (0, 3), (1, 2), (2, 0), (0, 9), (0, 13), (2, 6), (3, 0), (0, 17)];
        let packed = [(1, 4), (2, 6), (0, 11)];
        for (k, (side, spheres)) in cases.into_iter().chain(packed).enumerate() {
            let (mut boxes, triangle) = scene(side, spheres);
            if k >= cases.len() {
                for (j, b) in boxes.iter_mut().filter(|b| b.0.z > 0.0).enumerate() {
                    let c = Vec3A::new(0.05 * j as f32, 0.5, 1.5);
                    *b = (c - 0.3, c + 0.3);
                }
            }
            let bvh2 = binary(&boxes);
            let tri = |i: usize| triangle[i].then_some(([Vec3A::ZERO; 3], Vec3A::Z, 0, 0));
            // The boxes above the grid as other primitives (a test each), then as
            // plain spheres (two or three in one 4-wide test).
            for plain in [false, true] {
                let ball: Vec<bool> = triangle.iter().map(|t| plain && !t).collect();
                let sphere = |i: usize| ball[i].then(|| ((boxes[i].0 + boxes[i].1) * 0.5, 0.3, 0, false));
                let (bvh, order) = collapse(&bvh2, &boxes, &tri, &sphere);
                let ours = wide_cost(&bvh, &order, &triangle, &ball);
                let best = cheapest(&bvh2, &boxes, &triangle, &ball);
                assert!(
                    (ours - best).abs() <= 1e-5 * best,
                    "{side}, {spheres}, plain spheres {plain}: the collapse costs {ours}, the cheapest layout {best}"
                );
            }
        }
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
            let (bvh, order) = collapse(&bvh2, &boxes, &tri, &|_| None);
            let mut seen = leaves(&bvh, &order, &boxes, &triangle).concat();
            seen.sort_unstable();
            assert_eq!(seen, (0..n as u32).collect::<Vec<_>>());
        }
    }
}
