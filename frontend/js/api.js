// The REST API (backend/app/api/routes) as small async functions. Every path is relative to /api/v1.

import { saveBlob } from "./dom.js";

export const API = "/api/v1";

/** A non-2xx answer: `status`, and FastAPI's `detail` (a string, or a list of {loc, msg} for a 422). */
export class ApiError extends Error {
  constructor(status, detail) {
    super(typeof detail === "string" ? detail : `request failed with status ${status}`);
    this.status = status;
    this.detail = detail;
  }
}

const KEY_STORAGE = "wheelchair.apiKey";

/**
 * The API key sent as `Authorization: Bearer <key>` when the service has API_KEYS set (empty in open
 * local mode). Kept in this browser's localStorage.
 */
export const apiKey = {
  get: () => localStorage.getItem(KEY_STORAGE) ?? "",
  set(key) {
    if (key) localStorage.setItem(KEY_STORAGE, key);
    else localStorage.removeItem(KEY_STORAGE);
    defaultsPromise = null;
  },
};

const authHeaders = () => (apiKey.get() ? { Authorization: `Bearer ${apiKey.get()}` } : {});

async function request(method, path, body) {
  const init = { method, headers: { Accept: "application/json", ...authHeaders() } };
  if (body !== undefined) {
    init.headers["Content-Type"] = "application/json";
    init.body = JSON.stringify(body);
  }
  const response = await fetch(API + path, init);
  if (response.status === 204) return null;
  const text = await response.text();
  const data = text ? JSON.parse(text) : null;
  if (!response.ok) {
    const error = new ApiError(response.status, data && data.detail !== undefined ? data.detail : text);
    if (response.status === 401) window.dispatchEvent(new CustomEvent("api-unauthorized", { detail: error }));
    throw error;
  }
  return data;
}

const query = (params) => {
  const entries = Object.entries(params).filter(([, v]) => v !== undefined && v !== null);
  return entries.length ? "?" + new URLSearchParams(entries).toString() : "";
};

let defaultsPromise = null;

/** Parameters, design variables, objectives, scenarios and study defaults (fetched once per page load). */
export function getDefaults() {
  defaultsPromise ??= request("GET", "/defaults/").catch((error) => {
    defaultsPromise = null;
    throw error;
  });
  return defaultsPromise;
}

/** The OpenAPI document (field limits for inline validation). */
export const getOpenApi = () => request("GET", "/openapi.json");

export const listOptimisations = (params = {}) => request("GET", "/optimisations/" + query({ limit: 200, ...params }));
export const getOptimisation = (id) => request("GET", `/optimisations/${id}`);
export const createOptimisation = (body) => request("POST", "/optimisations/", body);
export const updateOptimisation = (id, body) => request("PATCH", `/optimisations/${id}`, body);
export const cancelOptimisation = (id) => request("POST", `/optimisations/${id}/cancel`);
export const deleteOptimisation = (id) => request("DELETE", `/optimisations/${id}`);
export const getProgress = (id, after = -1) => request("GET", `/optimisations/${id}/progress` + query({ after }));
export const getFront = (id) => request("GET", `/optimisations/${id}/front`);
export const frontExportUrl = (id, format) => `${API}/optimisations/${id}/front.${format}`;
/** 2 to 4 finished studies on their common objectives, hypervolumes against one reference point. */
export const compareOptimisations = (ids) => request("GET", "/optimisations/compare" + query({ ids: ids.join(",") }));
export const eventsUrl = (id) => `${API}/optimisations/${id}/events`;

export const createSimulation = (body) => request("POST", "/simulations/", body);
export const listSimulations = (params = {}) => request("GET", "/simulations/" + query({ limit: 20, ...params }));
export const historiesCsvUrl = (id) => `${API}/simulations/${id}/histories.csv`;
export const getSimulation = (id, maxPoints) =>
  request("GET", `/simulations/${id}` + query(maxPoints ? { histories: true, max_points: maxPoints } : {}));

export const TERMINAL = new Set(["succeeded", "failed", "cancelled"]);

/** Save a file the API serves (a plain link cannot send the key, so fetch it and hand over a Blob). */
export async function download(url, filename) {
  const response = await fetch(url, { headers: authHeaders() });
  if (!response.ok) throw new ApiError(response.status, (await response.text()) || response.statusText);
  saveBlob(await response.blob(), filename);
}
export const createEvaluation = (body) => request("POST", "/evaluations/", body);
export const getEvaluation = (id) => request("GET", `/evaluations/${id}`);
