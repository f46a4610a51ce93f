//! The browser page of `agrivib serve`: one HTML page, a script of four ES modules and one style
//! sheet, embedded in the binary (`include_str!`), so that the page works offline and needs no
//! build step.
//!
//! The page itself is public (it holds no data); everything it shows comes from the `/v1` API,
//! which it calls with the bearer token the user typed (kept in `sessionStorage`, never in a
//! URL). A Content-Security-Policy of `'self'` only keeps the page from loading anything from
//! elsewhere, even if a later change tried to.

use crate::http::App;
use axum::http::{header, HeaderValue};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use std::sync::Arc;

/// The page and its assets: path, text, media type. The script is four ES modules (`app.js`
/// imports the others), split by concern.
const ASSETS: [(&str, &str, &str); 6] = [
    ("/", include_str!("assets/index.html"), "text/html"),
    (
        "/assets/app.css",
        include_str!("assets/app.css"),
        "text/css",
    ),
    (
        "/assets/app.js",
        include_str!("assets/app.js"),
        "text/javascript",
    ),
    (
        "/assets/core.js",
        include_str!("assets/core.js"),
        "text/javascript",
    ),
    (
        "/assets/form.js",
        include_str!("assets/form.js"),
        "text/javascript",
    ),
    (
        "/assets/views.js",
        include_str!("assets/views.js"),
        "text/javascript",
    ),
];

/// The page may load its own script, style and API answers, plot images made from those
/// answers (`blob:`) and the empty favicon (`data:`); nothing else.
const CONTENT_SECURITY_POLICY: &str = "default-src 'none'; script-src 'self'; \
     style-src 'self'; img-src 'self' blob: data:; connect-src 'self'; \
     base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

/// Whether a path is the page or one of its assets: the only paths besides the health check
/// that need no token (they hold no data).
pub fn is_page_path(path: &str) -> bool {
    ASSETS.iter().any(|(p, _, _)| *p == path)
}

/// The routes of the page and its assets.
pub fn routes() -> Router<Arc<App>> {
    ASSETS
        .iter()
        .fold(Router::new(), |router, &(path, text, media_type)| {
            router.route(path, get(move || async move { asset(text, media_type) }))
        })
}

fn asset(text: &'static str, media_type: &'static str) -> Response {
    let mut response = text.into_response();
    let headers = response.headers_mut();
    headers.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_str(&format!("{media_type}; charset=utf-8")).expect("a valid media type"),
    );
    // The assets change with the binary: revalidate rather than serve a stale script.
    headers.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    headers.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(CONTENT_SECURITY_POLICY),
    );
    headers.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    response
}
