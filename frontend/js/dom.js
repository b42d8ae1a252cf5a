// A tiny element builder and the page-wide error banner.

/**
 * h("button", {class: "primary", onclick: fn}, "Run") -> <button class="primary">Run</button>.
 * Attributes starting with "on" become listeners; `html` sets innerHTML (only for our own markup,
 * e.g. symbols from labels.js); null/false attributes and children are skipped.
 */
export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs)) {
    if (value === null || value === undefined || value === false) continue;
    if (key.startsWith("on") && typeof value === "function") el.addEventListener(key.slice(2), value);
    else if (key === "html") el.innerHTML = value;
    else if (key === "dataset") Object.assign(el.dataset, value);
    else if (value === true) el.setAttribute(key, "");
    else el.setAttribute(key, value);
  }
  append(el, children);
  return el;
}

function append(el, children) {
  for (const child of children.flat(Infinity)) {
    if (child === null || child === undefined || child === false) continue;
    el.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
}

/** Replace the children of `el`. */
export function replace(el, ...children) {
  el.replaceChildren();
  append(el, children);
  return el;
}

const banner = () => document.getElementById("banner");

/** Show an error that belongs to no field (network down, 500, ...). */
export function showBanner(message) {
  const el = banner();
  el.textContent = message;
  el.hidden = false;
}

export function clearBanner() {
  banner().hidden = true;
}

/** A progress bar with an accessible value: {el, set(fraction, status)}. */
export function progressBar(label) {
  const bar = h("span", { class: "bar", style: "width: 0%" });
  const text = h("span", { class: "label" }, "0 %");
  const el = h("div", { class: "progress", role: "progressbar", "aria-label": label, "aria-valuemin": 0, "aria-valuemax": 100, "aria-valuenow": 0 }, bar, text);
  return {
    el,
    set(fraction, status) {
      const percent = Math.round(Math.max(0, Math.min(1, fraction || 0)) * 100);
      bar.style.width = `${percent}%`;
      el.setAttribute("aria-valuenow", percent);
      el.className = `progress ${status ?? ""}`;
      text.textContent = `${percent} %`;
    },
  };
}

export function badge(status) {
  return h("span", { class: `badge ${status}`, dataset: { status } }, status);
}

/** Hand a file to the browser's downloads (a Blob: a file the page made, or one fetched with the API key). */
export function saveBlob(blob, filename) {
  const link = document.createElement("a");
  link.href = URL.createObjectURL(blob);
  link.download = filename;
  link.click();
  setTimeout(() => URL.revokeObjectURL(link.href), 1000);
}
