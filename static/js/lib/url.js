// The dashboard's one URL helper. The server names its routes root-relative ('/api/solve', share links
// '/s/abc', '/viewer/page/<token>', '/?study=<id>'); the page resolves them against its base, the
// <base href> the server writes (its path prefix + '/'), so the dashboard works under a proxy's prefix
// and a page served over https gets https:// links and wss:// websockets by itself.

/** the absolute URL of a root-relative path of this server (an absolute URL stays as it is) */
export const appURL = (path) => new URL(String(path).replace(/^\/+/, ''), document.baseURI).href;

/** the page's own path below the base: '/s/abc' for <prefix>/s/abc */
export function appPath() {
  const base = new URL(document.baseURI).pathname;
  return location.pathname.startsWith(base) ? `/${location.pathname.slice(base.length)}` : location.pathname;
}
