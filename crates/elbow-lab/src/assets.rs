//! The page's files, embedded in the binary at build time. Nothing else is ever served: a
//! name not in [`ASSETS`] is a 404, so no path reaches the file system.

use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};

/// `(name, content type, bytes)` of every file the page needs.
pub const ASSETS: &[(&str, &str, &[u8])] = &[
    (
        "index.html",
        "text/html; charset=utf-8",
        include_bytes!("../assets/index.html"),
    ),
    (
        "lab.js",
        "text/javascript; charset=utf-8",
        include_bytes!("../assets/lab.js"),
    ),
    (
        "lab-scene.js",
        "text/javascript; charset=utf-8",
        include_bytes!("../assets/lab-scene.js"),
    ),
    (
        "lab-plots.js",
        "text/javascript; charset=utf-8",
        include_bytes!("../assets/lab-plots.js"),
    ),
    (
        "lab-arm.js",
        "text/javascript; charset=utf-8",
        include_bytes!("../assets/lab-arm.js"),
    ),
    (
        "lab-test.js",
        "text/javascript; charset=utf-8",
        include_bytes!("../assets/lab-test.js"),
    ),
    (
        "lab.css",
        "text/css; charset=utf-8",
        include_bytes!("../assets/lab.css"),
    ),
];

/// The embedded file `name`, or 404.
pub fn response(name: &str) -> Response {
    match ASSETS.iter().find(|(n, _, _)| *n == name) {
        Some((_, mime, bytes)) => (
            [
                (header::CONTENT_TYPE, *mime),
                (header::CACHE_CONTROL, "no-cache"),
                (
                    header::CONTENT_SECURITY_POLICY,
                    "default-src 'self'; img-src 'self' data:; style-src 'self' 'unsafe-inline'",
                ),
                (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
            ],
            *bytes,
        )
            .into_response(),
        None => (StatusCode::NOT_FOUND, "no such asset").into_response(),
    }
}
