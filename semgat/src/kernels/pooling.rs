//! The graph embedding's attention pooling per graph, forward and backward (see
//! [`crate::Pooling`]): context `c = tanh(m)`, node weights `w_i = sigmoid(f_i . c)`, graph
//! vector `e = sum_i w_i f_i`, where `m` is the mean of the self-attention's output (paper)
//! or `mean_i(f_i) W` (SimGNN).

/// The pooling of one graph from its nodes `f` (`[n, d]`) and context `c`: the node weights
/// into `w` and the graph vector into `e`.
pub(crate) fn pool(f: &[f32], c: &[f32], w: &mut [f32], e: &mut [f32]) {
    let d = c.len();
    e.fill(0.0);
    for (fi, wi) in f.chunks_exact(d).zip(w.iter_mut()) {
        let u: f32 = fi.iter().zip(c).map(|(a, b)| a * b).sum();
        *wi = 1.0 / (1.0 + (-u).exp());
        for (o, &v) in e.iter_mut().zip(fi) {
            *o += *wi * v;
        }
    }
}

/// The backward pass of [`pool`]: adds the gradient at `f` to `g_f` and returns the gradient
/// at the context's argument `m` (through the tanh).
pub(crate) fn pool_backward(
    f: &[f32],
    c: &[f32],
    w: &[f32],
    g_e: &[f32],
    g_f: &mut [f32],
) -> Vec<f32> {
    let d = c.len();
    let mut g_c = vec![0f32; d];
    for ((fi, &wi), gi) in f.chunks_exact(d).zip(w).zip(g_f.chunks_exact_mut(d)) {
        let g_w: f32 = fi.iter().zip(g_e).map(|(a, b)| a * b).sum();
        let g_u = g_w * wi * (1.0 - wi);
        for (((g, &ge), &cv), (gc, &fv)) in
            gi.iter_mut().zip(g_e).zip(c).zip(g_c.iter_mut().zip(fi))
        {
            *g += wi * ge + g_u * cv;
            *gc += g_u * fv;
        }
    }
    g_c.iter()
        .zip(c)
        .map(|(g, cv)| g * (1.0 - cv * cv))
        .collect()
}

/// The mean over the nodes of `x` (`[n, d]`).
pub(crate) fn node_mean(x: &[f32], d: usize) -> Vec<f32> {
    let n = x.len() / d.max(1);
    let mut m = vec![0f32; d];
    for row in x.chunks_exact(d) {
        for (a, &v) in m.iter_mut().zip(row) {
            *a += v;
        }
    }
    for a in m.iter_mut() {
        *a /= n.max(1) as f32;
    }
    m
}

/// `tanh(m)`.
pub(crate) fn context(m: &[f32]) -> Vec<f32> {
    m.iter().map(|v| v.tanh()).collect()
}
