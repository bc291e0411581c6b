// Independent check of dbc/psocal.dbc against the codec: loads the DBC with candied (a DBC
// decoder that shares no code with the firmware), decodes every frame that dbc_vectors
// printed and compares each signal with the physical value the vector expects.
//
// usage: dbc_vectors | node check.mjs path/to/psocal.dbc
//
// Also checks the DBC itself: every line parses, every message is 8 bytes of little-endian
// signals that do not overlap, every message is exercised by a vector and every signal of a
// decoded message is compared. Exits 1 on any failure.
import { Dbc, Can } from 'candied';
import fs from 'node:fs';
import { createRequire } from 'node:module';

const REQUIRED_CANDIED = '2.2.0';

const failures = [];
const fail = (what) => failures.push(what);

function readStdin() {
  try {
    return fs.readFileSync(0, 'utf8');
  } catch (error) {
    return '';
  }
}

function candiedVersion() {
  const require = createRequire(import.meta.url);
  return require('candied/package.json').version;
}

/** Structural checks the decoder would not notice. */
function checkMessages(messages) {
  for (const message of messages.values()) {
    if (message.dlc !== 8) fail(`${message.name}: DLC ${message.dlc}, expected 8`);
    const used = new Array(64).fill(null);
    for (const signal of message.signals.values()) {
      const where = `${message.name}.${signal.name}`;
      if (signal.endian !== 'Intel') fail(`${where}: not little-endian (Intel)`);
      if (signal.multiplexer || (signal.multiplex ?? '').trim().length > 0) {
        fail(`${where}: multiplexed; candied decodes multiplexed signals unconditionally`);
      }
      if (signal.startBit + signal.length > 64) fail(`${where}: beyond the 8-byte payload`);
      for (let bit = signal.startBit; bit < Math.min(64, signal.startBit + signal.length); ++bit) {
        if (used[bit]) fail(`${where}: bit ${bit} also belongs to ${used[bit]}`);
        used[bit] = signal.name;
      }
      // [min, max] must be what the raw field can express, or decoders that clamp to it
      // (candied does) would distort values at the ends.
      const rawMin = signal.signed ? -(2 ** (signal.length - 1)) : 0;
      const rawMax = signal.signed ? 2 ** (signal.length - 1) - 1 : 2 ** signal.length - 1;
      const physMin = rawMin * signal.factor + signal.offset;
      const physMax = rawMax * signal.factor + signal.offset;
      const slack = Math.abs(signal.factor) / 2;
      if (signal.min < physMin - slack || signal.max > physMax + slack || signal.min > signal.max) {
        fail(`${where}: range [${signal.min}, ${signal.max}] not within the field's ` +
             `[${physMin}, ${physMax}]`);
      }
    }
  }
}

function main() {
  const dbcPath = process.argv[2];
  if (!dbcPath) {
    console.error('usage: dbc_vectors | node check.mjs path/to/psocal.dbc');
    return 2;
  }
  const version = candiedVersion();
  if (version !== REQUIRED_CANDIED) {
    console.error(`candied ${version} is installed, the check is pinned to ${REQUIRED_CANDIED}: ` +
                  'run npm ci in tests/protocol/dbc-check');
    return 1;
  }

  const dbc = new Dbc();
  let database;
  try {
    database = dbc.load(fs.readFileSync(dbcPath, 'ascii'), true);
  } catch (error) {
    console.error(`${dbcPath}: ${error.message}`);
    return 1;
  }
  checkMessages(database.messages);
  const can = new Can();
  can.database = database;

  const lines = readStdin().split('\n').filter((line) => line.trim().length > 0);
  if (lines.length === 0) fail('no vectors on standard input');
  const exercised = new Set();
  let compared = 0;
  for (const [index, line] of lines.entries()) {
    let vector;
    try {
      vector = JSON.parse(line);
    } catch (error) {
      fail(`vector ${index + 1}: not JSON (${error.message})`);
      continue;
    }
    const where = `vector ${index + 1} (${vector.message}, id 0x${vector.id.toString(16)})`;
    const decoded = can.decode(can.createFrame(vector.id, vector.data));
    if (!decoded) {
      fail(`${where}: no DBC message has this identifier and DLC ${vector.dlc}`);
      continue;
    }
    exercised.add(decoded.name);
    if (decoded.name !== vector.message) fail(`${where}: the DBC calls it ${decoded.name}`);
    const message = database.messages.get(decoded.name);
    for (const name of message.signals.keys()) {
      if (!(name in vector.expect)) fail(`${where}: signal ${name} not covered by the vector`);
    }
    for (const [name, expected] of Object.entries(vector.expect)) {
      const bound = decoded.boundSignals.get(name);
      if (!bound) {
        fail(`${where}: the DBC message has no signal ${name}`);
        continue;
      }
      const signal = message.signals.get(name);
      const tolerance = Math.abs(signal.factor) / 2 + 1e-9 * Math.abs(expected);
      if (typeof bound.value !== 'number' || !(Math.abs(bound.value - expected) <= tolerance)) {
        fail(`${where}: ${name} decodes to ${bound.value} (raw ${bound.rawValue}), ` +
             `expected ${expected} +- ${tolerance}`);
      }
      ++compared;
    }
    for (const [name, label] of Object.entries(vector.labels ?? {})) {
      const bound = decoded.boundSignals.get(name);
      if (bound && bound.physValue !== label) {
        fail(`${where}: ${name} reads "${bound.physValue}", expected value label "${label}"`);
      }
    }
  }
  for (const name of database.messages.keys()) {
    if (!exercised.has(name)) fail(`message ${name}: no vector exercises it`);
  }

  for (const failure of failures) console.error(`FAIL ${failure}`);
  console.log(`dbc check with candied ${version}: ${lines.length} frames of ` +
              `${database.messages.size} messages, ${compared} signals compared, ` +
              `${failures.length} failure${failures.length === 1 ? '' : 's'}`);
  return failures.length === 0 ? 0 : 1;
}

process.exitCode = main();
