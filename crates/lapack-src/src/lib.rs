//! The BLAS and LAPACK routines that clarabel's PSD cone calls (`?gemm ?gemv ?symv ?syrk
//! ?syr2k`, `?syevr ?potrf ?potrs ?gesdd ?gesvd ?gesv`), with the reference Fortran interface:
//! every argument by pointer, matrices column-major with a leading dimension, `info` as LAPACK
//! sets it, and a workspace query (`lwork = -1`) answered with the size these implementations
//! need (none beyond one element). The level-2/3 BLAS and the Cholesky and LU factorisations are
//! the textbook loops; the symmetric eigendecomposition and the SVD are faer's. Single precision
//! goes through double.
//!
//! Only what clarabel asks for is supported: `?syevr` with `range = 'A'`, the SVDs with compact
//! or no vectors. Anything else returns the `info` of an illegal argument, never a wrong answer.

#![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]

use std::os::raw::{c_char, c_int};

use faer::{Mat, Side};

/// A column-major matrix in caller memory: `rows × cols` with leading dimension `ld`.
struct View<T> {
    p: *mut T,
    ld: usize,
}

impl<T: Copy> View<T> {
    fn new(p: *const T, ld: c_int) -> Self {
        View { p: p as *mut T, ld: ld.max(1) as usize }
    }
    unsafe fn get(&self, i: usize, j: usize) -> T {
        *self.p.add(i + j * self.ld)
    }
    unsafe fn set(&self, i: usize, j: usize, v: T) {
        *self.p.add(i + j * self.ld) = v;
    }
}

unsafe fn ch(c: *const c_char) -> u8 {
    (*c as u8).to_ascii_uppercase()
}

unsafe fn dim(n: *const c_int) -> usize {
    (*n).max(0) as usize
}

/// The index of element `k` of a strided vector of `len` (the reference BLAS convention for a
/// negative stride: it runs backwards from the end).
fn at(k: usize, len: usize, inc: c_int) -> usize {
    if inc >= 0 {
        k * inc as usize
    } else {
        (len - 1 - k) * (-inc) as usize
    }
}

/// The arithmetic the routines need, for f32 and f64.
trait Real:
    Copy
    + PartialOrd
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
{
    const ZERO: Self;
    const ONE: Self;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    fn to_f64(self) -> f64;
    fn of(x: f64) -> Self;
}

macro_rules! real {
    ($t:ty) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
            }
            fn abs(self) -> Self {
                <$t>::abs(self)
            }
            fn to_f64(self) -> f64 {
                self as f64
            }
            fn of(x: f64) -> Self {
                x as $t
            }
        }
    };
}
real!(f32);
real!(f64);

// ---------------------------------------------------------------- BLAS

/// C := α·op(A)·op(B) + β·C (C is m×n; C is not read where β = 0).
unsafe fn gemm<T: Real>(
    ta: u8,
    tb: u8,
    m: usize,
    n: usize,
    k: usize,
    alpha: T,
    a: View<T>,
    b: View<T>,
    beta: T,
    c: View<T>,
) {
    let opa = |i: usize, l: usize| if ta == b'N' { a.get(i, l) } else { a.get(l, i) };
    let opb = |l: usize, j: usize| if tb == b'N' { b.get(l, j) } else { b.get(j, l) };
    for j in 0..n {
        for i in 0..m {
            let mut s = T::ZERO;
            for l in 0..k {
                s = s + opa(i, l) * opb(l, j);
            }
            let old = if beta == T::ZERO { T::ZERO } else { beta * c.get(i, j) };
            c.set(i, j, alpha * s + old);
        }
    }
}

/// y := α·op(A)·x + β·y, A m×n.
unsafe fn gemv<T: Real>(
    t: u8,
    m: usize,
    n: usize,
    alpha: T,
    a: View<T>,
    x: *const T,
    incx: c_int,
    beta: T,
    y: *mut T,
    incy: c_int,
) {
    let (rows, cols) = if t == b'N' { (m, n) } else { (n, m) };
    let mut out = vec![T::ZERO; rows];
    for (i, o) in out.iter_mut().enumerate() {
        let mut s = T::ZERO;
        for l in 0..cols {
            let aij = if t == b'N' { a.get(i, l) } else { a.get(l, i) };
            s = s + aij * *x.add(at(l, cols, incx));
        }
        *o = s;
    }
    for (i, o) in out.into_iter().enumerate() {
        let yi = y.add(at(i, rows, incy));
        *yi = alpha * o + if beta == T::ZERO { T::ZERO } else { beta * *yi };
    }
}

/// Element (i, j) of a symmetric matrix stored in its `uplo` triangle.
unsafe fn sym<T: Real>(a: &View<T>, upper: bool, i: usize, j: usize) -> T {
    let (r, c) = if (i <= j) == upper { (i, j) } else { (j, i) };
    a.get(r, c)
}

/// y := α·A·x + β·y, A n×n symmetric.
unsafe fn symv<T: Real>(
    uplo: u8,
    n: usize,
    alpha: T,
    a: View<T>,
    x: *const T,
    incx: c_int,
    beta: T,
    y: *mut T,
    incy: c_int,
) {
    let upper = uplo == b'U';
    let mut out = vec![T::ZERO; n];
    for (i, o) in out.iter_mut().enumerate() {
        let mut s = T::ZERO;
        for l in 0..n {
            s = s + sym(&a, upper, i, l) * *x.add(at(l, n, incx));
        }
        *o = s;
    }
    for (i, o) in out.into_iter().enumerate() {
        let yi = y.add(at(i, n, incy));
        *yi = alpha * o + if beta == T::ZERO { T::ZERO } else { beta * *yi };
    }
}

/// C := α·(op(A)·op(B)ᵀ + [op(B)·op(A)ᵀ]) + β·C on C's `uplo` triangle, C n×n, op(A) n×k;
/// `b` None for ?syrk (B = A, one product).
unsafe fn syrk2<T: Real>(
    uplo: u8,
    t: u8,
    n: usize,
    k: usize,
    alpha: T,
    a: View<T>,
    b: Option<View<T>>,
    beta: T,
    c: View<T>,
) {
    let op = |m: &View<T>, i: usize, l: usize| if t == b'N' { m.get(i, l) } else { m.get(l, i) };
    for j in 0..n {
        let (from, to) = if uplo == b'U' { (0, j + 1) } else { (j, n) };
        for i in from..to {
            let mut s = T::ZERO;
            for l in 0..k {
                s = s + match &b {
                    None => op(&a, i, l) * op(&a, j, l),
                    Some(b) => op(&a, i, l) * op(b, j, l) + op(b, i, l) * op(&a, j, l),
                };
            }
            let old = if beta == T::ZERO { T::ZERO } else { beta * c.get(i, j) };
            c.set(i, j, alpha * s + old);
        }
    }
}

// ---------------------------------------------------------------- LAPACK

/// A faer matrix of f64 from a caller matrix's elements.
fn to_mat<T: Real>(m: usize, n: usize, f: impl Fn(usize, usize) -> T) -> Mat<f64> {
    Mat::from_fn(m, n, |i, j| f(i, j).to_f64())
}

/// A = V·diag(w)·Vᵀ for all eigenvalues, ascending (`range = 'A'`).
unsafe fn syevr<T: Real>(
    jobz: u8,
    range: u8,
    uplo: u8,
    n: usize,
    a: View<T>,
    m: *mut c_int,
    w: *mut T,
    z: View<T>,
    isuppz: *mut c_int,
    work: *mut T,
    lwork: c_int,
    iwork: *mut c_int,
    liwork: c_int,
    info: *mut c_int,
) {
    *info = 0;
    if jobz != b'N' && jobz != b'V' {
        *info = -1;
        return;
    }
    if range != b'A' {
        *info = -2;
        return;
    }
    if lwork == -1 || liwork == -1 {
        *work = T::ONE;
        *iwork = 1;
        return;
    }
    *m = n as c_int;
    if n == 0 {
        return;
    }
    let upper = uplo == b'U';
    let full = to_mat(n, n, |i, j| unsafe { sym(&a, upper, i, j) });
    let Ok(evd) = full.self_adjoint_eigen(Side::Lower) else {
        *info = 1;
        return;
    };
    let (s, u) = (evd.S(), evd.U());
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&x, &y| s[x].total_cmp(&s[y]));
    for (k, &src) in order.iter().enumerate() {
        *w.add(k) = T::of(s[src]);
        if jobz == b'V' {
            for i in 0..n {
                z.set(i, k, T::of(u[(i, src)]));
            }
            *isuppz.add(2 * k) = 1;
            *isuppz.add(2 * k + 1) = n as c_int;
        }
    }
}

/// A = UᵀU (`uplo = 'U'`) or L·Lᵀ, in place; info = k where the leading minor of order k is not
/// positive definite.
unsafe fn potrf<T: Real>(uplo: u8, n: usize, a: View<T>, info: *mut c_int) {
    *info = 0;
    let upper = uplo == b'U';
    // Work on L (the lower factor); the upper one is its transpose.
    let get = |i: usize, j: usize| if upper { a.get(j, i) } else { a.get(i, j) };
    let set = |i: usize, j: usize, v: T| if upper { a.set(j, i, v) } else { a.set(i, j, v) };
    for j in 0..n {
        let mut d = get(j, j);
        for l in 0..j {
            d = d - get(j, l) * get(j, l);
        }
        if !(d > T::ZERO) {
            *info = (j + 1) as c_int;
            return;
        }
        let d = d.sqrt();
        set(j, j, d);
        for i in j + 1..n {
            let mut s = get(i, j);
            for l in 0..j {
                s = s - get(i, l) * get(j, l);
            }
            set(i, j, s / d);
        }
    }
}

/// Solves A·X = B with the factor of ?potrf.
unsafe fn potrs<T: Real>(uplo: u8, n: usize, nrhs: usize, a: View<T>, b: View<T>, info: *mut c_int) {
    *info = 0;
    let upper = uplo == b'U';
    let l = |i: usize, j: usize| if upper { a.get(j, i) } else { a.get(i, j) };
    for r in 0..nrhs {
        // L·y = b, then Lᵀ·x = y.
        for i in 0..n {
            let mut s = b.get(i, r);
            for k in 0..i {
                s = s - l(i, k) * b.get(k, r);
            }
            b.set(i, r, s / l(i, i));
        }
        for i in (0..n).rev() {
            let mut s = b.get(i, r);
            for k in i + 1..n {
                s = s - l(k, i) * b.get(k, r);
            }
            b.set(i, r, s / l(i, i));
        }
    }
}

/// A = U·diag(s)·Vᵀ, singular values descending; `u_cols`/`vt_rows`: how many singular vectors
/// to write (0 for none, min(m, n) for the compact ones).
unsafe fn svd<T: Real>(
    m: usize,
    n: usize,
    a: View<T>,
    s: *mut T,
    u: Option<View<T>>,
    vt: Option<View<T>>,
    info: *mut c_int,
) {
    *info = 0;
    let k = m.min(n);
    if k == 0 {
        return;
    }
    let full = to_mat(m, n, |i, j| unsafe { a.get(i, j) });
    let Ok(dec) = full.thin_svd() else {
        *info = 1;
        return;
    };
    let (sv, uu, vv) = (dec.S(), dec.U(), dec.V());
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&x, &y| sv[y].total_cmp(&sv[x]));
    for (c, &src) in order.iter().enumerate() {
        *s.add(c) = T::of(sv[src]);
        if let Some(u) = &u {
            for i in 0..m {
                u.set(i, c, T::of(uu[(i, src)]));
            }
        }
        if let Some(vt) = &vt {
            for j in 0..n {
                vt.set(c, j, T::of(vv[(j, src)]));
            }
        }
    }
}

/// A·X = B by LU with partial pivoting; A holds L and U after, ipiv the (1-based) pivots.
unsafe fn gesv<T: Real>(n: usize, nrhs: usize, a: View<T>, ipiv: *mut c_int, b: View<T>, info: *mut c_int) {
    *info = 0;
    for j in 0..n {
        let p = (j..n).fold(j, |best, i| if a.get(i, j).abs() > a.get(best, j).abs() { i } else { best });
        *ipiv.add(j) = (p + 1) as c_int;
        if a.get(p, j) == T::ZERO {
            if *info == 0 {
                *info = (j + 1) as c_int;
            }
            continue;
        }
        if p != j {
            for c in 0..n {
                let t = a.get(j, c);
                a.set(j, c, a.get(p, c));
                a.set(p, c, t);
            }
        }
        let d = a.get(j, j);
        for i in j + 1..n {
            let f = a.get(i, j) / d;
            a.set(i, j, f);
            for c in j + 1..n {
                a.set(i, c, a.get(i, c) - f * a.get(j, c));
            }
        }
    }
    if *info != 0 {
        return;
    }
    for r in 0..nrhs {
        for j in 0..n {
            let p = (*ipiv.add(j) - 1) as usize;
            if p != j {
                let t = b.get(j, r);
                b.set(j, r, b.get(p, r));
                b.set(p, r, t);
            }
        }
        for i in 0..n {
            let mut s = b.get(i, r);
            for k in 0..i {
                s = s - a.get(i, k) * b.get(k, r);
            }
            b.set(i, r, s);
        }
        for i in (0..n).rev() {
            let mut s = b.get(i, r);
            for k in i + 1..n {
                s = s - a.get(i, k) * b.get(k, r);
            }
            b.set(i, r, s / a.get(i, i));
        }
    }
}

/// The vectors an SVD job asks for: 'A' (all) is more than the compact set these routines
/// write, so it is refused as an illegal argument.
fn svd_job(job: u8) -> Option<bool> {
    match job {
        b'S' => Some(true),
        b'N' => Some(false),
        _ => None,
    }
}

// ---------------------------------------------------------------- the Fortran names

macro_rules! fortran {
    ($t:ty, $gemm:ident, $gemv:ident, $symv:ident, $syrk:ident, $syr2k:ident, $syevr:ident, $potrf:ident, $potrs:ident, $gesdd:ident, $gesvd:ident, $gesv:ident) => {
        #[no_mangle]
        pub unsafe extern "C" fn $gemm(
            ta: *const c_char,
            tb: *const c_char,
            m: *const c_int,
            n: *const c_int,
            k: *const c_int,
            alpha: *const $t,
            a: *const $t,
            lda: *const c_int,
            b: *const $t,
            ldb: *const c_int,
            beta: *const $t,
            c: *mut $t,
            ldc: *const c_int,
        ) {
            gemm(
                ch(ta),
                ch(tb),
                dim(m),
                dim(n),
                dim(k),
                *alpha,
                View::new(a, *lda),
                View::new(b, *ldb),
                *beta,
                View::new(c, *ldc),
            );
        }

        #[no_mangle]
        pub unsafe extern "C" fn $gemv(
            t: *const c_char,
            m: *const c_int,
            n: *const c_int,
            alpha: *const $t,
            a: *const $t,
            lda: *const c_int,
            x: *const $t,
            incx: *const c_int,
            beta: *const $t,
            y: *mut $t,
            incy: *const c_int,
        ) {
            gemv(ch(t), dim(m), dim(n), *alpha, View::new(a, *lda), x, *incx, *beta, y, *incy);
        }

        #[no_mangle]
        pub unsafe extern "C" fn $symv(
            uplo: *const c_char,
            n: *const c_int,
            alpha: *const $t,
            a: *const $t,
            lda: *const c_int,
            x: *const $t,
            incx: *const c_int,
            beta: *const $t,
            y: *mut $t,
            incy: *const c_int,
        ) {
            symv(ch(uplo), dim(n), *alpha, View::new(a, *lda), x, *incx, *beta, y, *incy);
        }

        #[no_mangle]
        pub unsafe extern "C" fn $syrk(
            uplo: *const c_char,
            t: *const c_char,
            n: *const c_int,
            k: *const c_int,
            alpha: *const $t,
            a: *const $t,
            lda: *const c_int,
            beta: *const $t,
            c: *mut $t,
            ldc: *const c_int,
        ) {
            syrk2(ch(uplo), ch(t), dim(n), dim(k), *alpha, View::new(a, *lda), None, *beta, View::new(c, *ldc));
        }

        #[no_mangle]
        pub unsafe extern "C" fn $syr2k(
            uplo: *const c_char,
            t: *const c_char,
            n: *const c_int,
            k: *const c_int,
            alpha: *const $t,
            a: *const $t,
            lda: *const c_int,
            b: *const $t,
            ldb: *const c_int,
            beta: *const $t,
            c: *mut $t,
            ldc: *const c_int,
        ) {
            syrk2(
                ch(uplo),
                ch(t),
                dim(n),
                dim(k),
                *alpha,
                View::new(a, *lda),
                Some(View::new(b, *ldb)),
                *beta,
                View::new(c, *ldc),
            );
        }

        #[no_mangle]
        pub unsafe extern "C" fn $syevr(
            jobz: *const c_char,
            range: *const c_char,
            uplo: *const c_char,
            n: *const c_int,
            a: *mut $t,
            lda: *const c_int,
            _vl: *const $t,
            _vu: *const $t,
            _il: *const c_int,
            _iu: *const c_int,
            _abstol: *const $t,
            m: *mut c_int,
            w: *mut $t,
            z: *mut $t,
            ldz: *const c_int,
            isuppz: *mut c_int,
            work: *mut $t,
            lwork: *const c_int,
            iwork: *mut c_int,
            liwork: *const c_int,
            info: *mut c_int,
        ) {
            syevr(
                ch(jobz),
                ch(range),
                ch(uplo),
                dim(n),
                View::new(a, *lda),
                m,
                w,
                View::new(z, *ldz),
                isuppz,
                work,
                *lwork,
                iwork,
                *liwork,
                info,
            );
        }

        #[no_mangle]
        pub unsafe extern "C" fn $potrf(
            uplo: *const c_char,
            n: *const c_int,
            a: *mut $t,
            lda: *const c_int,
            info: *mut c_int,
        ) {
            potrf(ch(uplo), dim(n), View::new(a, *lda), info);
        }

        #[no_mangle]
        pub unsafe extern "C" fn $potrs(
            uplo: *const c_char,
            n: *const c_int,
            nrhs: *const c_int,
            a: *const $t,
            lda: *const c_int,
            b: *mut $t,
            ldb: *const c_int,
            info: *mut c_int,
        ) {
            potrs(ch(uplo), dim(n), dim(nrhs), View::new(a, *lda), View::new(b, *ldb), info);
        }

        #[no_mangle]
        pub unsafe extern "C" fn $gesdd(
            jobz: *const c_char,
            m: *const c_int,
            n: *const c_int,
            a: *mut $t,
            lda: *const c_int,
            s: *mut $t,
            u: *mut $t,
            ldu: *const c_int,
            vt: *mut $t,
            ldvt: *const c_int,
            work: *mut $t,
            lwork: *const c_int,
            _iwork: *mut c_int,
            info: *mut c_int,
        ) {
            let Some(vectors) = svd_job(ch(jobz)) else {
                *info = -1;
                return;
            };
            if *lwork == -1 {
                *work = <$t as Real>::ONE;
                *info = 0;
                return;
            }
            let (u, vt) = if vectors { (Some(View::new(u, *ldu)), Some(View::new(vt, *ldvt))) } else { (None, None) };
            svd(dim(m), dim(n), View::new(a, *lda), s, u, vt, info);
        }

        #[no_mangle]
        pub unsafe extern "C" fn $gesvd(
            jobu: *const c_char,
            jobvt: *const c_char,
            m: *const c_int,
            n: *const c_int,
            a: *mut $t,
            lda: *const c_int,
            s: *mut $t,
            u: *mut $t,
            ldu: *const c_int,
            vt: *mut $t,
            ldvt: *const c_int,
            work: *mut $t,
            lwork: *const c_int,
            info: *mut c_int,
        ) {
            let (Some(want_u), Some(want_vt)) = (svd_job(ch(jobu)), svd_job(ch(jobvt))) else {
                *info = -1;
                return;
            };
            if *lwork == -1 {
                *work = <$t as Real>::ONE;
                *info = 0;
                return;
            }
            let u = want_u.then(|| View::new(u, *ldu));
            let vt = want_vt.then(|| View::new(vt, *ldvt));
            svd(dim(m), dim(n), View::new(a, *lda), s, u, vt, info);
        }

        #[no_mangle]
        pub unsafe extern "C" fn $gesv(
            n: *const c_int,
            nrhs: *const c_int,
            a: *mut $t,
            lda: *const c_int,
            ipiv: *mut c_int,
            b: *mut $t,
            ldb: *const c_int,
            info: *mut c_int,
        ) {
            gesv(dim(n), dim(nrhs), View::new(a, *lda), ipiv, View::new(b, *ldb), info);
        }
    };
}

fortran!(f64, dgemm_, dgemv_, dsymv_, dsyrk_, dsyr2k_, dsyevr_, dpotrf_, dpotrs_, dgesdd_, dgesvd_, dgesv_);
fortran!(f32, sgemm_, sgemv_, ssymv_, ssyrk_, ssyr2k_, ssyevr_, spotrf_, spotrs_, sgesdd_, sgesvd_, sgesv_);

#[cfg(test)]
mod tests;
