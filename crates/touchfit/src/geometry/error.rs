//! The one error type of the geometry area.

/// What can go wrong when building features or meshes, or reading mesh files.
///
/// Mesh variants carry `mesh`, the mesh's name (its file name when read from a file), so
/// that a message says which input is bad.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A direction that must be non-zero (a normal, an axis) is zero or not finite.
    #[error("{what}: the direction must be a finite non-zero vector, found {value:?}")]
    BadDirection {
        /// Which parameter.
        what: &'static str,
        /// The vector given.
        value: [f64; 3],
    },
    /// A scalar or point parameter is NaN or infinite.
    #[error("{what}: not a finite number")]
    NotFiniteParameter {
        /// Which parameter.
        what: &'static str,
    },
    /// A length (radius, height) that must be positive is not.
    #[error("{what} must be positive and finite, found {value}")]
    NotPositive {
        /// Which parameter.
        what: &'static str,
        /// The value given.
        value: f64,
    },
    /// A parametric shape (a cradle, a prism) whose dimensions do not make a solid.
    #[error("shape {shape}: {reason}")]
    BadShape {
        /// The shape's name.
        shape: String,
        /// What is wrong.
        reason: String,
    },
    /// A face polygon is not a planar convex polygon with at least three vertices.
    #[error("face polygon: {reason}")]
    BadPolygon {
        /// What is wrong with it.
        reason: String,
    },
    /// A mesh file could not be read.
    #[error("mesh {mesh}: cannot read the file: {message}")]
    Io {
        /// The mesh (file name).
        mesh: String,
        /// The operating system's message.
        message: String,
    },
    /// A mesh file has a syntax error.
    #[error("mesh {mesh}, line {line}: {message}")]
    Parse {
        /// The mesh (file name).
        mesh: String,
        /// 1-based line (or, for binary STL, triangle record) number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A mesh file with no vertices or no faces.
    #[error("mesh {mesh}: the file has no {missing}")]
    Empty {
        /// The mesh (file name).
        mesh: String,
        /// "vertices" or "faces".
        missing: &'static str,
    },
    /// The file extension is neither .obj nor .stl.
    #[error("mesh {mesh}: unknown mesh format (expected .obj or .stl)")]
    UnknownFormat {
        /// The mesh (file name).
        mesh: String,
    },
    /// Fewer than four distinct points: no solid.
    #[error("mesh {mesh}: a convex solid needs at least 4 points, found {count}")]
    TooFewPoints {
        /// The mesh.
        mesh: String,
        /// How many points were given.
        count: usize,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("mesh {mesh}: vertex {index} is not finite ({value:?})")]
    NotFinite {
        /// The mesh.
        mesh: String,
        /// 0-based vertex index.
        index: usize,
        /// The vertex.
        value: [f64; 3],
    },
    /// Two vertices coincide (within the mesh tolerance).
    #[error("mesh {mesh}: vertices {first} and {second} coincide ({value:?})")]
    DuplicatePoints {
        /// The mesh.
        mesh: String,
        /// 0-based index of the first vertex.
        first: usize,
        /// 0-based index of the repeated vertex.
        second: usize,
        /// The shared position.
        value: [f64; 3],
    },
    /// All points are collinear or coplanar: the hull has no volume.
    #[error("mesh {mesh}: the points are {shape} (no volume)")]
    Degenerate {
        /// The mesh.
        mesh: String,
        /// "collinear" or "coplanar".
        shape: &'static str,
    },
    /// The faces do not form a closed surface (a missing face, an edge used by more than
    /// two faces, a vertex no face uses).
    #[error("mesh {mesh}: not a closed surface: {reason}")]
    NotClosed {
        /// The mesh.
        mesh: String,
        /// Which edge or vertex shows it.
        reason: String,
    },
    /// A number too large to compute with (its squares would overflow).
    #[error("mesh {mesh}: {what} is {value:e}, beyond the representable {max:e}")]
    OutOfRange {
        /// The mesh.
        mesh: String,
        /// Which quantity.
        what: &'static str,
        /// Its value.
        value: f64,
        /// The bound.
        max: f64,
    },
    /// A mesh file with vertices but no faces.
    #[error("mesh {mesh}: {vertices} vertices but no faces: a solid needs its surface")]
    NoFaces {
        /// The mesh (file name).
        mesh: String,
        /// How many vertices it has.
        vertices: usize,
    },
    /// The mesh is not convex.
    #[error("mesh {mesh}: not convex: {reason}")]
    NotConvex {
        /// The mesh.
        mesh: String,
        /// Which vertex or face shows it.
        reason: String,
    },
    /// A face refers to a vertex that does not exist, or has fewer than 3 corners.
    #[error("mesh {mesh}: face {face}: {reason}")]
    BadFace {
        /// The mesh.
        mesh: String,
        /// 0-based face index.
        face: usize,
        /// What is wrong.
        reason: String,
    },
    /// The convex hull construction lost its topology (numerically hopeless input).
    #[error("mesh {mesh}: convex hull construction failed: {reason}")]
    HullFailed {
        /// The mesh.
        mesh: String,
        /// Where it failed.
        reason: String,
    },
}
