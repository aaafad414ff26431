// A small program through a client generated from openapi/openapi.json (openapi-typescript types +
// openapi-fetch), as docs/clients.md shows it. Run by tests/service/test_generated_clients.py:
// type-checked with tsc --strict, then run by node against a live server (BASE_URL, API_TOKEN).
import createClient from "openapi-fetch";
import type { components, paths } from "./api.js";

declare const process: { env: Record<string, string | undefined> };  // node's, without @types/node

type Allocate = components["schemas"]["NonnegativeQPAllocate"];

const baseUrl = process.env.BASE_URL ?? "http://127.0.0.1:8000";
const token = process.env.API_TOKEN;
const client = createClient<paths>({ baseUrl, headers: token ? { Authorization: `Bearer ${token}` } : {} });

const body: Allocate = { torque: [1, 0, 0.5], strategy: "nonnegative_qp", options: { upper: { SO: 1.0 } } };
const ok = await client.POST("/v1/allocate", { body });
if (!ok.data) throw new Error(`allocate failed: ${JSON.stringify(ok.error)}`);
const tensions: Record<string, number> = ok.data.tensions;
if (Object.keys(tensions).length !== ok.data.muscles.length) throw new Error("one tension per muscle expected");

// An invalid torque (two components): the typed 422 error body.
const bad = await client.POST("/v1/allocate", { body: { ...body, torque: [1, 0] } as unknown as Allocate });
if (bad.response.status !== 422 || !bad.error) throw new Error(`expected 422, got ${bad.response.status}`);
const kind: components["schemas"]["ErrorResponse"]["error"] = bad.error.error;

// No token: 401 when the server sets API_TOKEN.
const anonymous = createClient<paths>({ baseUrl });
const denied = await anonymous.GET("/v1/strategies");

const listing = await client.GET("/v1/strategies");
if (!listing.data) throw new Error("strategies failed");

console.log(JSON.stringify({ status: ok.data.status, error: kind, unauthorized: denied.response.status,
                             strategies: listing.data.strategies.length }));
