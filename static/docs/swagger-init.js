// Swagger UI for /docs, from the assets of the installed fastapi-offline package (no CDN); this file
// is the page's only script of its own, so the app's CSP (script-src 'self') needs no exception.
window.ui = SwaggerUIBundle({
  url: new URL('openapi.json', document.baseURI).href,
  dom_id: '#swagger-ui',
  deepLinking: true,
});
