// Validates messages against Foxglove's published JSON schemas (@foxglove/schemas) with ajv.
// Reads JSON lines {"schema": "foxglove.SceneUpdate", "topic": ..., "data": {...}} on stdin;
// prints {"checked": n, "failures": [...]} as JSON and exits 1 if any message fails.
// Dependencies are installed by `make node-mcap` into .node/.
const path = require("path");
const readline = require("readline");
const base = path.join(__dirname, "..", ".node", "node_modules");
const schemas = require(path.join(base, "@foxglove/schemas/jsonschema"));
const Ajv = require(path.join(base, "ajv"));

const ajv = new Ajv({ allErrors: true, strict: false });
const validators = {};
function validator(name) {
  if (!(name in validators)) {
    const short = name.replace(/^foxglove\./, "");
    if (!(short in schemas)) throw new Error(`no published schema named ${name}`);
    validators[name] = ajv.compile(schemas[short]);
  }
  return validators[name];
}

async function main() {
  const rl = readline.createInterface({ input: process.stdin, crlfDelay: Infinity });
  let checked = 0;
  const failures = [];
  for await (const line of rl) {
    if (!line.trim()) continue;
    const msg = JSON.parse(line);
    const validate = validator(msg.schema);
    checked += 1;
    if (!validate(msg.data) && failures.length < 20) {
      failures.push({ topic: msg.topic, schema: msg.schema, errors: validate.errors });
    }
  }
  console.log(JSON.stringify({ checked, failures }));
  process.exit(failures.length ? 1 : 0);
}

main().catch((err) => {
  console.error(String(err));
  process.exit(2);
});
