// reachlab's service worker, written into dist/ by `cargo xtask dist` (xtask/src/offline.rs),
// which fills in VERSION (a hash of every file of this build) and FILES (their paths, relative
// to this file). After one visit the page loads and works with the network off.
//
// One build, one cache: installing fetches every file of the build into a cache named by its
// VERSION; activating deletes every other reachlab cache. A new build's worker waits (no
// skipWaiting) until no tab runs the old build, so a page never mixes two builds' files — its
// lazy wasm chunks, fetched later, come from the same cache as its first load.

const VERSION = "__VERSION__";
const FILES = __FILES__;
const PREFIX = "reachlab-";

self.addEventListener("install", (event) => {
  event.waitUntil(caches.open(VERSION).then((cache) => cache.addAll(FILES)));
});

self.addEventListener("activate", (event) => {
  event.waitUntil(
    caches
      .keys()
      .then((names) => Promise.all(names.filter((n) => n.startsWith(PREFIX) && n !== VERSION).map((n) => caches.delete(n))))
      .then(() => self.clients.claim()),
  );
});

// The build's own files (the page's address with or without a query or hash counts as
// index.html) come from the cache; everything else — a teacher's lesson on another server, say —
// goes to the network untouched.
const scope = new URL("./", self.location).href;
const ours = new Set(FILES.map((f) => new URL(f, scope).href));

self.addEventListener("fetch", (event) => {
  const request = event.request;
  if (request.method !== "GET") return;
  const url = new URL(request.url);
  url.hash = "";
  let key = url.href;
  if (url.search && url.pathname === new URL(scope).pathname) {
    url.search = "";
    key = url.href;
  }
  if (key === scope) key = new URL("index.html", scope).href;
  if (!ours.has(key)) return;
  // `caches.match` by name, not `caches.open`: a worker whose build has been replaced (its cache
  // deleted by the next build's) must not re-create an empty cache of its own on a late request;
  // it goes to the network instead.
  event.respondWith(
    caches.match(key, { cacheName: VERSION }).then((hit) => hit ?? fetch(request)),
  );
});
