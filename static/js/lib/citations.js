// Citations of the model specification ("MODEL.md s.6", "MODEL.md s.6/s.7", "MODEL.md section 5") in
// a page's text become links to the numbered sections of the model page (/model#s6): the page renders
// static/docs/model.md with an anchor per "## N." heading (app/web/routes/pages.py).

export const CITATION = /MODEL\.md(?: (?:s\.|section )(\d+)((?:\s*\/\s*s\.\d+)*))?/g;

/** the sections a citation names: "MODEL.md s.6/s.7" → ['6', '7']; a bare "MODEL.md" → [] */
export function citedSections(match) {
  return [...match.matchAll(/(?:s\.|section )(\d+)/g)].map((m) => m[1]);
}

/** the nodes of a text with each citation as links (`model#sN`, or the model page for a bare "MODEL.md") */
function linked(text, modelHref) {
  const out = [];
  let last = 0;
  for (const m of text.matchAll(CITATION)) {
    out.push(document.createTextNode(text.slice(last, m.index)));
    const sections = citedSections(m[0]);
    const link = (label, section) => Object.assign(document.createElement('a'), {
      href: section ? `${modelHref}#s${section}` : modelHref, textContent: label, className: 'model-cite',
      title: section ? `the model page, section ${section}` : 'the model page' });
    if (!sections.length) out.push(link('MODEL.md', null));
    sections.forEach((s, i) => {
      if (i) out.push(document.createTextNode('/'));
      out.push(link(i ? `s.${s}` : `MODEL.md s.${s}`, s));
    });
    last = m.index + m[0].length;
  }
  out.push(document.createTextNode(text.slice(last)));
  return out;
}

/** every citation in the text under `root` as links to the model page's sections */
export function linkCitations(root, modelHref = 'model') {
  const walker = document.createTreeWalker(root, NodeFilter.SHOW_TEXT);
  const hits = [];
  for (let n = walker.nextNode(); n; n = walker.nextNode()) {
    CITATION.lastIndex = 0;
    if (CITATION.test(n.nodeValue) && !n.parentElement.closest('a, script, style')) hits.push(n);
  }
  for (const n of hits) n.replaceWith(...linked(n.nodeValue, modelHref));
  return hits.length;
}
