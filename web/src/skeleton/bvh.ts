/**
 * BVH reading and writing, line for line the same as training/data/bvh.py: the same errors on
 * the same lines, and write_bvh prints the same bytes for the same data.
 *
 * A `Bvh` keeps the file's own data and knows nothing about pose vectors:
 *
 *   {
 *     names: ['joint_Root', 'Hips', 'Spine', …],          // root first
 *     parents: Int32Array [-1, 0, 1, …],                    // parents[j] < j
 *     offsets: Float64Array [J * 3],                        // OFFSET lines, file units (cm here)
 *     channels: [['Xposition', …, 'Zrotation', 'Xrotation', 'Yrotation'], …],
 *     endSites: Map { 5 => Float64Array [0, 0, 0], … },     // joint index → End Site OFFSET
 *     frameTime: 0.0333333,
 *     motion: Float64Array [F * C],                         // the MOTION rows, C channels each
 *   }
 */
import { refuse_non_finite } from './finite';

export const POSITION_CHANNELS = ['Xposition', 'Yposition', 'Zposition'] as const;
export const ROTATION_CHANNELS = ['Xrotation', 'Yrotation', 'Zrotation'] as const;
export type Channel = (typeof POSITION_CHANNELS)[number] | (typeof ROTATION_CHANNELS)[number];
const VALID_CHANNELS: readonly string[] = [...POSITION_CHANNELS, ...ROTATION_CHANNELS];

/** A malformed BVH file; the message names the source and the line, `clip.bvh:7: reason`. */
export class BvhError extends Error {
	readonly source: string;
	readonly line: number | null;
	readonly reason: string;

	constructor(source: string, line: number | null, reason: string) {
		super(`${line !== null ? `${source}:${line}` : source}: ${reason}`);
		this.name = 'BvhError';
		this.source = source;
		this.line = line;
		this.reason = reason;
	}
}

export interface Bvh {
	names: string[];
	parents: Int32Array;
	offsets: Float64Array;
	channels: Channel[][];
	endSites: Map<number, Float64Array>;
	frameTime: number;
	motion: Float64Array;
}

export function num_channels(bvh: Pick<Bvh, 'channels'>): number {
	let count = 0;
	for (const c of bvh.channels) count += c.length;
	return count;
}

export function num_frames(bvh: Bvh): number {
	const channels = num_channels(bvh);
	return channels > 0 ? bvh.motion.length / channels : 0;
}

/** [J] index of each joint's first channel in a motion row. */
export function channel_offsets(bvh: Pick<Bvh, 'channels'>): Int32Array {
	const start = new Int32Array(bvh.channels.length);
	for (let j = 1; j < start.length; j++) start[j] = start[j - 1] + bvh.channels[j - 1].length;
	return start;
}

// Python's str.split()/strip() whitespace and str.splitlines() breaks: JavaScript's \s
// differs (it takes U+FEFF, misses U+001C–U+001F and U+0085), and both readers must cut
// the same text into the same tokens and lines.
const SPACE = '\\t\\n\\v\\f\\r \\x1c-\\x1f\\x85\\xa0\\u1680\\u2000-\\u200a\\u2028\\u2029\\u202f\\u205f\\u3000';
const SPACE_RUN = new RegExp(`[${SPACE}]+`);
const SPACE_EDGES = new RegExp(`^[${SPACE}]+|[${SPACE}]+$`, 'g');
// biome-ignore lint/suspicious/noControlCharactersInRegex: U+001C–U+001E are line breaks to Python's str.splitlines(), which this reader must match
const LINE_BREAK = /\r\n|[\n\r\v\f\x1c-\x1e\x85\u2028\u2029]/;

function split_lines(text: string): string[] {
	const lines = text.split(LINE_BREAK);
	if (lines[lines.length - 1] === '') lines.pop();
	return lines;
}

function strip(text: string): string {
	return text.replace(SPACE_EDGES, '');
}

function words(line: string): string[] {
	const parts = line.split(SPACE_RUN);
	return parts.filter((w) => w !== '');
}

/** Python's repr() of a string, so messages read the same in both languages. */
function repr(text: string): string {
	if (text.includes("'") && !text.includes('"')) return `"${text.replace(/\\/g, '\\\\')}"`;
	return `'${text.replace(/\\/g, '\\\\').replace(/'/g, "\\'")}'`;
}

// What Python's float() accepts: decimal literals with optional '_' between digits, and
// inf/infinity/nan (which the callers then reject as not finite). Number() would also take
// '0x1f', '' and 'Infinity', and refuse '1_000'.
const DIGITS = '\\d(?:_?\\d)*';
const DECIMAL = new RegExp(`^[+-]?(?:(?:${DIGITS})?\\.${DIGITS}|${DIGITS}\\.?)(?:[eE][+-]?${DIGITS})?$`);
const SPECIAL = /^([+-]?)(inf|infinity|nan)$/i;

function parse_float(text: string): number | null {
	if (DECIMAL.test(text)) return Number(text.replace(/_/g, ''));
	const special = SPECIAL.exec(text);
	if (special === null) return null;
	if (special[2].toLowerCase() === 'nan') return NaN;
	return special[1] === '-' ? -Infinity : Infinity;
}

const UNSIGNED_INTEGER = /^\d+$/;

/** Whitespace tokens of the hierarchy with their 1-based line numbers. */
class Tokens {
	readonly words: string[] = [];
	readonly lines: number[] = [];
	pos = 0;

	constructor(
		lines: string[],
		readonly source: string,
	) {
		lines.forEach((line, index) => {
			if (strip(line).startsWith('#')) return; // comment lines (e.g. a licence header) are not part of the grammar
			for (const word of words(line)) {
				this.words.push(word);
				this.lines.push(index + 1);
			}
		});
	}

	line(): number | null {
		if (this.pos < this.words.length) return this.lines[this.pos];
		return this.lines.length > 0 ? this.lines[this.lines.length - 1] : null;
	}

	next(what: string): string {
		if (this.pos >= this.words.length)
			throw new BvhError(this.source, this.line(), `file ends early, expected ${what}`);
		return this.words[this.pos++];
	}

	expect(word: string): void {
		const line = this.line();
		const token = this.next(repr(word));
		if (token !== word) throw new BvhError(this.source, line, `expected ${repr(word)}, found ${repr(token)}`);
	}

	number(what: string): number {
		const line = this.line();
		const token = this.next(what);
		const value = parse_float(token);
		if (value === null) throw new BvhError(this.source, line, `${what} is not a number: ${repr(token)}`);
		if (!Number.isFinite(value)) throw new BvhError(this.source, line, `${what} is not finite: ${repr(token)}`);
		return value;
	}
}

/** Parses BVH text. Throws BvhError naming `source` and the line on any problem. */
export function parse_bvh(text: string, source = '<bvh>'): Bvh {
	const lines = split_lines(text);
	const motionLine = lines.findIndex((l) => strip(l).toUpperCase().startsWith('MOTION'));
	if (motionLine < 0) throw new BvhError(source, lines.length || null, 'no MOTION section (file truncated?)');
	const tokens = new Tokens(lines.slice(0, motionLine), source);
	const names: string[] = [];
	const parents: number[] = [];
	const offsets: number[] = [];
	const channels: Channel[][] = [];
	const endSites = new Map<number, Float64Array>();

	tokens.expect('HIERARCHY');
	tokens.expect('ROOT');

	const readJoint = (parent: number): void => {
		const nameLine = tokens.line();
		const name = tokens.next('joint name');
		if (names.includes(name)) throw new BvhError(source, nameLine, `joint name ${repr(name)} appears twice`);
		const index = names.length;
		names.push(name);
		parents.push(parent);
		tokens.expect('{');
		tokens.expect('OFFSET');
		for (let k = 0; k < 3; k++) offsets.push(tokens.number(`OFFSET of ${name}`));
		const channelLine = tokens.line();
		tokens.expect('CHANNELS');
		const countToken = tokens.next('channel count');
		if (!UNSIGNED_INTEGER.test(countToken)) {
			throw new BvhError(source, channelLine, `channel count of ${name} is not an integer: ${repr(countToken)}`);
		}
		const jointChannels: string[] = [];
		for (let k = 0, count = Number(countToken); k < count; k++) jointChannels.push(tokens.next(`channel of ${name}`));
		for (const ch of jointChannels) {
			if (!VALID_CHANNELS.includes(ch))
				throw new BvhError(source, channelLine, `unknown channel ${repr(ch)} on joint ${name}`);
		}
		if (new Set(jointChannels).size !== jointChannels.length) {
			throw new BvhError(source, channelLine, `repeated channel on joint ${name}`);
		}
		channels.push(jointChannels as Channel[]);
		for (;;) {
			const line = tokens.line();
			const word = tokens.next("JOINT, End Site or '}'");
			if (word === '}') return;
			if (word === 'JOINT') {
				readJoint(index);
			} else if (word === 'End') {
				tokens.expect('Site');
				tokens.expect('{');
				tokens.expect('OFFSET');
				const site = new Float64Array(3);
				for (let k = 0; k < 3; k++) site[k] = tokens.number(`End Site OFFSET of ${name}`);
				endSites.set(index, site);
				tokens.expect('}');
			} else {
				throw new BvhError(source, line, `expected JOINT, End Site or '}' in ${name}, found ${repr(word)}`);
			}
		}
	};

	readJoint(-1);
	if (tokens.pos !== tokens.words.length) {
		throw new BvhError(source, tokens.line(), `unexpected ${repr(tokens.words[tokens.pos])} after the hierarchy`);
	}

	const channelCount = num_channels({ channels });
	const [frames, frameTime, firstData] = read_motion_header(lines, motionLine, source);
	const dataLines: number[] = [];
	for (let i = firstData; i < lines.length; i++) if (strip(lines[i]) !== '') dataLines.push(i);
	if (frames === 0) throw new BvhError(source, motionLine + 2, 'the clip has zero frames');
	if (dataLines.length < frames) {
		throw new BvhError(source, lines.length, `file truncated: header says ${frames} frames, found ${dataLines.length}`);
	}
	if (dataLines.length > frames) {
		throw new BvhError(source, dataLines[frames] + 1, `header says ${frames} frames but more lines follow`);
	}
	const motion = read_motion_rows(lines, dataLines, channelCount, source);
	return {
		names,
		parents: Int32Array.from(parents),
		offsets: Float64Array.from(offsets),
		channels,
		endSites,
		frameTime,
		motion,
	};
}

function read_motion_header(lines: string[], motionLine: number, source: string): [number, number, number] {
	const fieldValue = (index: number, label: string): string => {
		if (index >= lines.length) throw new BvhError(source, index, `file ends before '${label}'`);
		const match = new RegExp(`^[${SPACE}]*${label}[${SPACE}]*(.*)$`).exec(lines[index]);
		if (match === null)
			throw new BvhError(source, index + 1, `expected '${label}', found ${repr(strip(lines[index]))}`);
		return strip(match[1]);
	};

	const framesText = fieldValue(motionLine + 1, 'Frames:');
	if (!UNSIGNED_INTEGER.test(framesText)) {
		throw new BvhError(source, motionLine + 2, `frame count is not an integer: ${repr(framesText)}`);
	}
	const timeText = fieldValue(motionLine + 2, 'Frame Time:');
	const frameTime = parse_float(timeText);
	if (frameTime === null) throw new BvhError(source, motionLine + 3, `frame time is not a number: ${repr(timeText)}`);
	if (!(frameTime > 0 && Number.isFinite(frameTime))) {
		throw new BvhError(source, motionLine + 3, `frame time must be positive, found ${repr(timeText)}`);
	}
	return [Number(framesText), frameTime, motionLine + 3];
}

function read_motion_rows(lines: string[], dataLines: number[], channelCount: number, source: string): Float64Array {
	const motion = new Float64Array(dataLines.length * channelCount); // [F * C]
	dataLines.forEach((index, frame) => {
		const values = words(lines[index]);
		if (values.length !== channelCount) {
			throw new BvhError(
				source,
				index + 1,
				`frame has ${values.length} values, the hierarchy declares ${channelCount} channels`,
			);
		}
		values.forEach((text, column) => {
			const value = parse_float(text);
			if (value === null) throw new BvhError(source, index + 1, `value ${column + 1} is not a number: ${repr(text)}`);
			if (!Number.isFinite(value))
				throw new BvhError(source, index + 1, `value ${column + 1} is not finite: ${repr(text)}`);
			motion[frame * channelCount + column] = value;
		});
	});
	return motion;
}

const TIE_DIGITS = 25;
const TIE_TAIL = '5' + '0'.repeat(TIE_DIGITS - 1);

/**
 * Python's `f"{value:.{digits}f}"`. toFixed breaks exact ties (0.0078125 at 6 digits) away
 * from zero, Python to even; printing 25 more digits, which toFixed does exactly, finds them.
 * That is slow, so only values whose scaled fraction is near ½ take that path (for
 * |value · 10^digits| < 10¹², the product's rounding error is < 10⁻⁴, far inside the 10⁻³ margin).
 */
export function format_fixed(value: number, digits: number): string {
	const scaled = Math.abs(value) * 10 ** digits;
	if (scaled < 1e12 && Math.abs(scaled - Math.floor(scaled) - 0.5) > 1e-3) return value.toFixed(digits);
	const exact = value.toFixed(digits + TIE_DIGITS);
	if (exact.endsWith(TIE_TAIL)) {
		const truncated = exact.slice(0, exact.length - TIE_DIGITS);
		if (Number(truncated[truncated.length - 1]) % 2 === 0) return truncated;
	}
	return value.toFixed(digits);
}

/** Fixed 6 decimals, as the dataset prints; '-0.000000' normalised to '0.000000'. */
export function format_number(value: number): string {
	const text = format_fixed(value, 6);
	return text === '-0.000000' ? '0.000000' : text;
}

function format_triple(values: ArrayLike<number>, start: number): string {
	return `${format_number(values[start])} ${format_number(values[start + 1])} ${format_number(values[start + 2])}`;
}

/**
 * `bvh`, unchanged when every number it would print is finite; else a NonFiniteError naming
 * the joint and frame (counted from 1), e.g. `walk.bvh: frame 12, joint Neck (Zrotation) is NaN`:
 * a NaN printed into a file is read back by no importer, and the message points at the cause.
 */
export function finite_bvh(bvh: Bvh, source = '<bvh>'): Bvh {
	refuse_non_finite(source, [bvh.frameTime], () => 'Frame Time');
	refuse_non_finite(source, bvh.offsets, (i) => `joint ${bvh.names[Math.floor(i / 3)]} (OFFSET ${'xyz'[i % 3]})`);
	for (const [j, site] of bvh.endSites)
		refuse_non_finite(source, site, (k) => `joint ${bvh.names[j]} (End Site OFFSET ${'xyz'[k]})`);
	const jointOf = bvh.channels.flatMap((channels, j) => channels.map(() => j)),
		channelOf = bvh.channels.flat();
	const C = channelOf.length;
	refuse_non_finite(
		source,
		bvh.motion,
		(i) => `frame ${Math.floor(i / C) + 1}, joint ${bvh.names[jointOf[i % C]]} (${channelOf[i % C]})`,
	);
	return bvh;
}

/**
 * BVH text for `bvh` (finite_bvh's check first; `source` names the file in its message).
 * Comments go before HIERARCHY only when asked, since not every importer accepts them.
 */
export function write_bvh(bvh: Bvh, headerComment?: string, source = '<bvh>'): string {
	finite_bvh(bvh, source);
	const out: string[] = [];
	const children: number[][] = bvh.names.map(() => []);
	for (let j = 1; j < bvh.parents.length; j++) children[bvh.parents[j]].push(j);

	const emit = (j: number, depth: number): void => {
		const pad = '\t'.repeat(depth);
		out.push(`${pad}${bvh.parents[j] < 0 ? 'ROOT' : 'JOINT'} ${bvh.names[j]}`);
		out.push(`${pad}{`);
		out.push(`${pad}\tOFFSET ${format_triple(bvh.offsets, 3 * j)}`);
		out.push(`${pad}\tCHANNELS ${bvh.channels[j].length} ${bvh.channels[j].join(' ')}`);
		for (const child of children[j]) emit(child, depth + 1);
		const site = bvh.endSites.get(j);
		if (site !== undefined) {
			out.push(`${pad}\tEnd Site`);
			out.push(`${pad}\t{`);
			out.push(`${pad}\t\tOFFSET ${format_triple(site, 0)}`);
			out.push(`${pad}\t}`);
		}
		out.push(`${pad}}`);
	};

	if (headerComment) for (const line of split_lines(headerComment)) out.push(`# ${line}`);
	out.push('HIERARCHY');
	emit(0, 0);
	out.push('MOTION');
	const frames = num_frames(bvh);
	const channelCount = num_channels(bvh);
	out.push(`Frames: ${frames}`);
	out.push(`Frame Time: ${format_fixed(bvh.frameTime, 7)}`);
	const row: string[] = new Array<string>(channelCount);
	for (let f = 0; f < frames; f++) {
		for (let c = 0; c < channelCount; c++) row[c] = format_number(bvh.motion[f * channelCount + c]);
		out.push(row.join(' '));
	}
	return out.join('\n') + '\n';
}
