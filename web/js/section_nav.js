// The sticky bar (header + section links, style.css .sticky-bar) and the mark of the section in
// view: on a page several screens long the links are only useful if they stay on screen and say
// where the reader is. The link of the section under the reading line carries
// aria-current="true" (styled, and read out by screen readers), kept up to date by an
// IntersectionObserver rather than a scroll handler, so scrolling itself costs nothing.

// bar: the sticky element; nav: the <nav> of links to headings (#id) inside main's sections.
export function trackSections(bar, nav) {
  const links = [...nav.querySelectorAll('a[href^="#"]')];
  const linkOf = new Map(links.map((a) => [document.getElementById(a.hash.slice(1))?.closest('section'), a]));
  // A section without a link of its own (the tables beside the live plan) belongs to the last
  // linked section before it.
  const sections = [...document.querySelectorAll('main section')];
  const owner = new Map();
  let link = null;
  for (const s of sections) {
    if (linkOf.has(s)) link = linkOf.get(s);
    if (link) owner.set(s, link);
  }
  const inBand = new Set();
  let atEnd = false;
  const mark = () => {
    // At the bottom of the page the last section may never reach the band: it is the current one.
    const under = atEnd ? sections.at(-1) : sections.find((s) => inBand.has(s));
    const current = under && owner.get(under);
    if (!current) return; // in a gap between sections: keep the mark
    for (const a of links) {
      if (a === current) a.setAttribute('aria-current', 'true'); else a.removeAttribute('aria-current');
    }
  };

  // The reading line: a band 1 % of the viewport high, 40 % down it (below the bar, which takes
  // at most about 20 % on a phone): the section under it is the one being read.
  const observer = new IntersectionObserver((entries) => {
    for (const e of entries) { if (e.isIntersecting) inBand.add(e.target); else inBand.delete(e.target); }
    mark();
  }, { rootMargin: '-40% 0px -59% 0px' });
  for (const s of owner.keys()) observer.observe(s);
  const end = document.createElement('div');
  end.className = 'page-end';
  end.setAttribute('aria-hidden', 'true');
  document.body.append(end);
  new IntersectionObserver(([e]) => { atEnd = e.isIntersecting; mark(); }).observe(end);

  // In-page links (the section bar, the skip link) land below the bar, not under it.
  new ResizeObserver(() => {
    document.documentElement.style.setProperty('--sticky-h', `${Math.ceil(bar.getBoundingClientRect().height)}px`);
  }).observe(bar);
}
