//! Bearer-token authentication: with a token set, every path but the health check and the
//! browser page's own files (which hold no data) needs `Authorization: Bearer <token>`,
//! compared in constant time.

use super::limits::HEALTH_PATH;
use super::problem::Problem;
use super::App;
use axum::extract::{Request, State};
use axum::http::{header, HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use std::sync::Arc;

/// With a token set, every path but [`HEALTH_PATH`] and the page's files
/// ([`crate::web::is_page_path`]) needs `Authorization: Bearer <token>`, compared in constant
/// time.
pub async fn auth_layer(State(app): State<Arc<App>>, request: Request, next: Next) -> Response {
    let Some(token) = &app.token else {
        return next.run(request).await;
    };
    if request.uri().path() == HEALTH_PATH || crate::web::is_page_path(request.uri().path()) {
        return next.run(request).await;
    }
    let presented = request
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split_once(' '))
        .filter(|(scheme, _)| scheme.eq_ignore_ascii_case("bearer"))
        .map(|(_, credentials)| credentials.trim());
    match presented {
        Some(credentials)
            if constant_time_eq::constant_time_eq(credentials.as_bytes(), token.as_bytes()) =>
        {
            next.run(request).await
        }
        _ => {
            let detail = if presented.is_some() {
                "the bearer token is not the server's token"
            } else {
                "this server needs `Authorization: Bearer <token>`"
            };
            let mut response = Problem::new(
                StatusCode::UNAUTHORIZED,
                "unauthorized",
                "Unauthorized",
                detail,
            )
            .field(
                "Authorization",
                if presented.is_some() {
                    "Bearer …"
                } else {
                    ""
                },
            )
            .into_response();
            response.headers_mut().insert(
                header::WWW_AUTHENTICATE,
                HeaderValue::from_static("Bearer realm=\"agrivib\""),
            );
            response
        }
    }
}
