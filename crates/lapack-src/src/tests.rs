//! Each routine against its definition, on seeded random matrices with leading dimensions
//! larger than the rows (as clarabel never passes, so that the strides are exercised).

use super::*;

/// A deterministic stream of numbers in [−1, 1] (xorshift), so the tests need no crate.
struct Draw(u64);

impl Draw {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn mat(&mut self, ld: usize, cols: usize) -> Vec<f64> {
        (0..ld * cols).map(|_| self.next()).collect()
    }
}

fn c(x: u8) -> c_char {
    x as c_char
}

fn el(a: &[f64], ld: usize, i: usize, j: usize) -> f64 {
    a[i + j * ld]
}

#[test]
fn gemm_is_the_matrix_product_for_every_transpose() {
    let mut d = Draw(7);
    let (m, n, k, ld) = (5, 4, 3, 7);
    for (ta, tb) in [(b'N', b'N'), (b'T', b'N'), (b'N', b'T'), (b'T', b'T')] {
        let a = d.mat(ld, 7);
        let b = d.mat(ld, 7);
        let c0 = d.mat(ld, n);
        let mut cc = c0.clone();
        let (alpha, beta) = (0.7, -0.3);
        let ldi = ld as c_int;
        unsafe {
            dgemm_(
                &c(ta),
                &c(tb),
                &(m as c_int),
                &(n as c_int),
                &(k as c_int),
                &alpha,
                a.as_ptr(),
                &ldi,
                b.as_ptr(),
                &ldi,
                &beta,
                cc.as_mut_ptr(),
                &ldi,
            )
        };
        for i in 0..m {
            for j in 0..n {
                let s: f64 = (0..k)
                    .map(|l| {
                        (if ta == b'N' { el(&a, ld, i, l) } else { el(&a, ld, l, i) })
                            * (if tb == b'N' { el(&b, ld, l, j) } else { el(&b, ld, j, l) })
                    })
                    .sum();
                assert!((el(&cc, ld, i, j) - (alpha * s + beta * el(&c0, ld, i, j))).abs() < 1e-14);
            }
            // Rows past m are the caller's and stay as they were.
            assert_eq!(el(&cc, ld, m, 0), el(&c0, ld, m, 0));
        }
    }
}

#[test]
fn syevr_gives_ascending_eigenpairs_of_the_upper_triangle() {
    let mut d = Draw(11);
    for n in [1usize, 2, 6, 17] {
        let ld = n + 2;
        let a0 = d.mat(ld, n);
        let mut a = a0.clone();
        let (mut m, mut info) = (0, 0);
        let mut w = vec![0.0; n];
        let mut z = vec![0.0; n * n];
        let mut isuppz = vec![0; 2 * n];
        let (mut work, mut iwork) = (vec![0.0; 1], vec![0; 1]);
        let ni = n as c_int;
        unsafe {
            dsyevr_(
                &c(b'V'),
                &c(b'A'),
                &c(b'U'),
                &ni,
                a.as_mut_ptr(),
                &(ld as c_int),
                &0.0,
                &0.0,
                &0,
                &0,
                &-1.0,
                &mut m,
                w.as_mut_ptr(),
                z.as_mut_ptr(),
                &ni,
                isuppz.as_mut_ptr(),
                work.as_mut_ptr(),
                &-1,
                iwork.as_mut_ptr(),
                &-1,
                &mut info,
            );
            assert_eq!(info, 0);
            dsyevr_(
                &c(b'V'),
                &c(b'A'),
                &c(b'U'),
                &ni,
                a.as_mut_ptr(),
                &(ld as c_int),
                &0.0,
                &0.0,
                &0,
                &0,
                &-1.0,
                &mut m,
                w.as_mut_ptr(),
                z.as_mut_ptr(),
                &ni,
                isuppz.as_mut_ptr(),
                work.as_mut_ptr(),
                &1,
                iwork.as_mut_ptr(),
                &1,
                &mut info,
            );
        }
        assert_eq!((info, m), (0, n as c_int));
        assert!(w.windows(2).all(|p| p[0] <= p[1]), "{w:?}");
        // A·v = λ·v with A the symmetric matrix of a0's upper triangle, and VᵀV = I.
        let sym = |i: usize, j: usize| if i <= j { el(&a0, ld, i, j) } else { el(&a0, ld, j, i) };
        for k in 0..n {
            for i in 0..n {
                let av: f64 = (0..n).map(|l| sym(i, l) * z[l + k * n]).sum();
                assert!((av - w[k] * z[i + k * n]).abs() < 1e-12, "n {n}");
            }
            for l in 0..n {
                let dot: f64 = (0..n).map(|i| z[i + k * n] * z[i + l * n]).sum();
                assert!((dot - if k == l { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
    }
    // Only range 'A' is implemented: anything else is an illegal argument, not a wrong answer.
    let mut info = 0;
    let mut one = [1.0];
    unsafe {
        dsyevr_(
            &c(b'V'),
            &c(b'I'),
            &c(b'U'),
            &1,
            one.as_mut_ptr(),
            &1,
            &0.0,
            &0.0,
            &1,
            &1,
            &-1.0,
            &mut 0,
            one.as_mut_ptr(),
            one.as_mut_ptr(),
            &1,
            [0; 2].as_mut_ptr(),
            one.as_mut_ptr(),
            &1,
            [0].as_mut_ptr(),
            &1,
            &mut info,
        )
    };
    assert_eq!(info, -2);
}

#[test]
fn potrf_potrs_and_gesv_solve_a_system() {
    let mut d = Draw(5);
    let n = 9;
    let g = d.mat(n, n);
    // A = GᵀG + I is positive definite.
    let a: Vec<f64> = (0..n * n)
        .map(|e| {
            let (i, j) = (e % n, e / n);
            (0..n).map(|l| g[l + i * n] * g[l + j * n]).sum::<f64>() + if i == j { 1.0 } else { 0.0 }
        })
        .collect();
    let b0 = d.mat(n, 2);
    let check = |x: &[f64]| {
        for r in 0..2 {
            for i in 0..n {
                let ax: f64 = (0..n).map(|l| a[i + l * n] * x[l + r * n]).sum();
                assert!((ax - b0[i + r * n]).abs() < 1e-10);
            }
        }
    };
    let ni = n as c_int;
    for uplo in [b'U', b'L'] {
        let (mut f, mut x, mut info) = (a.clone(), b0.clone(), 0);
        unsafe {
            dpotrf_(&c(uplo), &ni, f.as_mut_ptr(), &ni, &mut info);
            assert_eq!(info, 0);
            dpotrs_(&c(uplo), &ni, &2, f.as_ptr(), &ni, x.as_mut_ptr(), &ni, &mut info);
        }
        check(&x);
    }
    let (mut f, mut x, mut info, mut ipiv) = (g.clone(), b0.clone(), 0, vec![0; n]);
    unsafe { dgesv_(&ni, &2, f.as_mut_ptr(), &ni, ipiv.as_mut_ptr(), x.as_mut_ptr(), &ni, &mut info) };
    assert_eq!(info, 0);
    for r in 0..2 {
        for i in 0..n {
            let gx: f64 = (0..n).map(|l| g[i + l * n] * x[l + r * n]).sum();
            assert!((gx - b0[i + r * n]).abs() < 1e-9);
        }
    }
    // Not positive definite: the order of the failing minor.
    let mut neg = vec![1.0, 2.0, 2.0, 1.0];
    let mut info = 0;
    unsafe { dpotrf_(&c(b'U'), &2, neg.as_mut_ptr(), &2, &mut info) };
    assert_eq!(info, 2);
}

#[test]
fn gesdd_and_gesvd_reconstruct_with_descending_singular_values() {
    let mut d = Draw(3);
    for (m, n) in [(6, 6), (7, 4), (3, 5)] {
        let a0 = d.mat(m, n);
        let k = m.min(n);
        for dd in [true, false] {
            let mut a = a0.clone();
            let (mut s, mut u, mut vt, mut info) = (vec![0.0; k], vec![0.0; m * k], vec![0.0; k * n], 0);
            let mut work = vec![0.0; 1];
            let (mi, ni, ki) = (m as c_int, n as c_int, k as c_int);
            unsafe {
                if dd {
                    dgesdd_(
                        &c(b'S'),
                        &mi,
                        &ni,
                        a.as_mut_ptr(),
                        &mi,
                        s.as_mut_ptr(),
                        u.as_mut_ptr(),
                        &mi,
                        vt.as_mut_ptr(),
                        &ki,
                        work.as_mut_ptr(),
                        &1,
                        [0; 64].as_mut_ptr(),
                        &mut info,
                    );
                } else {
                    dgesvd_(
                        &c(b'S'),
                        &c(b'S'),
                        &mi,
                        &ni,
                        a.as_mut_ptr(),
                        &mi,
                        s.as_mut_ptr(),
                        u.as_mut_ptr(),
                        &mi,
                        vt.as_mut_ptr(),
                        &ki,
                        work.as_mut_ptr(),
                        &1,
                        &mut info,
                    );
                }
            }
            assert_eq!(info, 0);
            assert!(s.windows(2).all(|p| p[0] >= p[1]) && s[k - 1] >= 0.0, "{s:?}");
            for i in 0..m {
                for j in 0..n {
                    let r: f64 = (0..k).map(|l| u[i + l * m] * s[l] * vt[l + j * k]).sum();
                    assert!((r - el(&a0, m, i, j)).abs() < 1e-12, "{m}×{n}");
                }
            }
        }
    }
}

#[test]
fn symv_syrk_syr2k_and_gemv_match_their_definitions() {
    let mut d = Draw(19);
    let (n, k, ld) = (5, 3, 6);
    let a = d.mat(ld, 6);
    let b = d.mat(ld, 6);
    let x = d.mat(2 * n, 1);
    let y0 = d.mat(2 * n, 1);
    let (alpha, beta) = (1.3, 0.4);
    let (ni, ki, ldi) = (n as c_int, k as c_int, ld as c_int);
    let sym = |i: usize, j: usize| if i <= j { el(&a, ld, i, j) } else { el(&a, ld, j, i) };
    // symv and gemv with stride 2.
    let mut y = y0.clone();
    unsafe { dsymv_(&c(b'U'), &ni, &alpha, a.as_ptr(), &ldi, x.as_ptr(), &2, &beta, y.as_mut_ptr(), &2) };
    for i in 0..n {
        let s: f64 = (0..n).map(|l| sym(i, l) * x[2 * l]).sum();
        assert!((y[2 * i] - (alpha * s + beta * y0[2 * i])).abs() < 1e-13);
    }
    let mut y = y0.clone();
    unsafe { dgemv_(&c(b'T'), &ki, &ni, &alpha, a.as_ptr(), &ldi, x.as_ptr(), &1, &beta, y.as_mut_ptr(), &1) };
    for i in 0..n {
        let s: f64 = (0..k).map(|l| el(&a, ld, l, i) * x[l]).sum();
        assert!((y[i] - (alpha * s + beta * y0[i])).abs() < 1e-13);
    }
    // syrk / syr2k on the lower triangle, A and B n×k ('N').
    let c0 = d.mat(ld, n);
    let (mut c1, mut c2) = (c0.clone(), c0.clone());
    unsafe {
        dsyrk_(&c(b'L'), &c(b'N'), &ni, &ki, &alpha, a.as_ptr(), &ldi, &beta, c1.as_mut_ptr(), &ldi);
        dsyr2k_(&c(b'L'), &c(b'N'), &ni, &ki, &alpha, a.as_ptr(), &ldi, b.as_ptr(), &ldi, &beta, c2.as_mut_ptr(), &ldi);
    }
    for j in 0..n {
        for i in 0..n {
            let aa: f64 = (0..k).map(|l| el(&a, ld, i, l) * el(&a, ld, j, l)).sum();
            let ab: f64 =
                (0..k).map(|l| el(&a, ld, i, l) * el(&b, ld, j, l) + el(&b, ld, i, l) * el(&a, ld, j, l)).sum();
            if i >= j {
                assert!((el(&c1, ld, i, j) - (alpha * aa + beta * el(&c0, ld, i, j))).abs() < 1e-13);
                assert!((el(&c2, ld, i, j) - (alpha * ab + beta * el(&c0, ld, i, j))).abs() < 1e-13);
            } else {
                assert_eq!(el(&c1, ld, i, j), el(&c0, ld, i, j), "the other triangle is untouched");
            }
        }
    }
}
