// Reads an MCAP file with the TypeScript reference reader (@mcap/core, indexed) and prints
// {"topic": count, ...} as JSON. Usage: node tools/mcap_validate.js FILE
// Dependencies are installed by `make node-mcap` into .node/.
const path = require("path");
const fs = require("fs/promises");
const base = path.join(__dirname, "..", ".node", "node_modules");
const { McapIndexedReader } = require(path.join(base, "@mcap/core"));
const { loadDecompressHandlers } = require(path.join(base, "@mcap/support"));

async function main() {
  const handle = await fs.open(process.argv[2], "r");
  const readable = {
    size: async () => BigInt((await handle.stat()).size),
    read: async (offset, length) => {
      const buffer = new Uint8Array(Number(length));
      await handle.read(buffer, 0, Number(length), Number(offset));
      return buffer;
    },
  };
  const reader = await McapIndexedReader.Initialize({
    readable,
    decompressHandlers: await loadDecompressHandlers(),
  });
  const counts = {};
  for await (const message of reader.readMessages()) {
    const topic = reader.channelsById.get(message.channelId).topic;
    counts[topic] = (counts[topic] || 0) + 1;
  }
  await handle.close();
  console.log(JSON.stringify(counts));
}

main().catch((err) => {
  console.error(String(err));
  process.exit(1);
});
