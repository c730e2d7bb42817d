import { describe, expect, it } from 'vitest';
import { BvhError, format_fixed, format_number, num_frames, parse_bvh, write_bvh } from '../../web/src/skeleton/bvh';
import { readText } from './fixtures';
import { rng } from '../../web/src/math/random';

const FILE = 'synthetic.bvh';
const text = readText('tests/fixtures/synthetic.bvh');
const lines = text.split('\n'); // lines[i] is line i + 1; the file ends with '\n'

/** The file with line `number` (1-based) passed through `edit`. */
function editLine(number: number, edit: (line: string) => string): string {
	return lines.map((l, i) => (i === number - 1 ? edit(l) : l)).join('\n');
}

function replaceValue(number: number, column: number, value: string): string {
	return editLine(number, (l) =>
		l
			.split(' ')
			.map((v, c) => (c === column - 1 ? value : v))
			.join(' '),
	);
}

function errorOf(bvhText: string): BvhError {
	try {
		parse_bvh(bvhText, FILE);
	} catch (error) {
		expect(error).toBeInstanceOf(BvhError);
		return error as BvhError;
	}
	throw new Error('expected a BvhError');
}

describe('parse_bvh and write_bvh', () => {
	it('reads the synthetic clip of the dataset skeleton', () => {
		const bvh = parse_bvh(text, FILE);
		expect(bvh.names).toHaveLength(22);
		expect(bvh.names.slice(0, 3)).toEqual(['joint_Root', 'Hips', 'Spine']);
		expect(Array.from(bvh.parents.slice(0, 6))).toEqual([-1, 0, 1, 2, 3, 4]);
		expect(bvh.channels[1]).toEqual(['Xposition', 'Yposition', 'Zposition', 'Zrotation', 'Xrotation', 'Yrotation']);
		expect(Array.from(bvh.offsets.slice(6, 9))).toEqual([15.7357, 0, 0]);
		expect([...bvh.endSites.keys()].map((j) => bvh.names[j])).toEqual(['Head', 'Hand_L', 'Hand_R', 'Toes_L', 'Toes_R']);
		expect(bvh.frameTime).toBe(0.0333333);
		expect(num_frames(bvh)).toBe(40);
		expect(bvh.motion).toHaveLength(40 * 132);
	});

	it('writes the same bytes as training/data/bvh.py (the fixture is its output)', () => {
		expect(write_bvh(parse_bvh(text, FILE))).toBe(text);
	});

	it('round trips read → write → read exactly', () => {
		const first = parse_bvh(text, FILE);
		const again = parse_bvh(write_bvh(first), 'again.bvh');
		expect(again).toEqual(first);
	});

	it('writes a header comment that it reads back past', () => {
		const written = write_bvh(parse_bvh(text, FILE), 'made by Motion Lab\nCC BY-NC 4.0');
		expect(written.startsWith('# made by Motion Lab\n# CC BY-NC 4.0\nHIERARCHY\n')).toBe(true);
		expect(parse_bvh(written, FILE)).toEqual(parse_bvh(text, FILE));
	});

	it('reads CRLF files and comment lines before HIERARCHY', () => {
		const withComments = `# licence header\n  # indented comment\n${text}`.replace(/\n/g, '\r\n');
		expect(parse_bvh(withComments, FILE)).toEqual(parse_bvh(text, FILE));
		// Line numbers still count the comment lines.
		expect(errorOf(`# one\n# two\n${lines.slice(0, -6).join('\n')}\n`).message).toBe(
			`${FILE}:171: file truncated: header says 40 frames, found 35`,
		);
	});
});

describe('bad BVH input names the file and the line', () => {
	// The same messages as training/data/bvh.py gives for the same edits.
	const cases: [string, () => string, string][] = [
		[
			'truncated MOTION rows',
			() => `${lines.slice(0, -6).join('\n')}\n`,
			'169: file truncated: header says 40 frames, found 35',
		],
		[
			'a file cut in the middle of a row',
			() => text.slice(0, -200),
			'174: frame has 113 values, the hierarchy declares 132 channels',
		],
		[
			'a file cut inside the hierarchy',
			() => `${lines.slice(0, 60).join('\n')}\n`,
			'60: no MOTION section (file truncated?)',
		],
		['a file cut after MOTION', () => `${lines.slice(0, 131).join('\n')}\nMOTION\n`, "132: file ends before 'Frames:'"],
		[
			'a frame line with a missing value',
			() => editLine(140, (l) => l.split(' ').slice(0, -1).join(' ')),
			'140: frame has 131 values, the hierarchy declares 132 channels',
		],
		['a non-numeric frame value', () => replaceValue(150, 8, 'abc'), "150: value 8 is not a number: 'abc'"],
		['a NaN frame value', () => replaceValue(150, 8, 'nan'), "150: value 8 is not finite: 'nan'"],
		['a hexadecimal frame value', () => replaceValue(150, 8, '0x1f'), "150: value 8 is not a number: '0x1f'"],
		[
			'zero frames',
			() => `${lines.slice(0, 132).join('\n')}\nFrames: 0\nFrame Time: 0.0333333\n`,
			'133: the clip has zero frames',
		],
		[
			'a frame count that is not a number',
			() => text.replace('Frames: 40', 'Frames: forty'),
			"133: frame count is not an integer: 'forty'",
		],
		[
			'a negative frame time',
			() => text.replace('Frame Time: 0.0333333', 'Frame Time: -1'),
			"134: frame time must be positive, found '-1'",
		],
		['more rows than frames', () => `${text}1 2 3\n`, '175: header says 40 frames but more lines follow'],
		[
			'an unknown channel',
			() => editLine(13, (l) => l.replace('Zrotation', 'Wrotation')),
			"13: unknown channel 'Wrotation' on joint Spine",
		],
		[
			'a channel count that is not a number',
			() => editLine(13, (l) => l.replace('CHANNELS 6', 'CHANNELS six')),
			"13: channel count of Spine is not an integer: 'six'",
		],
		[
			'a duplicate joint name',
			() => editLine(14, (l) => l.replace('Chest', 'Spine')),
			"14: joint name 'Spine' appears twice",
		],
		[
			'a non-numeric OFFSET',
			() => text.replace('OFFSET 15.735700 0.000000 0.000000', 'OFFSET 15.735700 x 0.000000'),
			"12: OFFSET of Spine is not a number: 'x'",
		],
		['a misspelt End Site', () => text.replace('End Site', 'End Sight'), "26: expected 'Site', found 'Sight'"],
		[
			'no HIERARCHY keyword',
			() => text.replace('HIERARCHY', 'HIERARCHIE'),
			"1: expected 'HIERARCHY', found 'HIERARCHIE'",
		],
	];

	it.each(cases)('%s', (_, make, expected) => {
		const error = errorOf(make());
		expect(error.message).toBe(`${FILE}:${expected}`);
		expect(error.source).toBe(FILE);
		expect(error.line).toBe(Number(expected.split(':')[0]));
	});

	it('a value wrapped onto the next row names the short row', () => {
		// Counted per row: a total that happens to be right does not hide a short row.
		const rows = [...lines];
		const moved = rows[139].split(' ');
		rows[140] = `${moved.pop()} ${rows[140]}`;
		rows[139] = moved.join(' ');
		expect(errorOf(rows.join('\n')).message).toBe(
			`${FILE}:140: frame has 131 values, the hierarchy declares 132 channels`,
		);
	});

	it('an empty file names only the file', () => {
		expect(errorOf('').message).toBe(`${FILE}: no MOTION section (file truncated?)`);
	});

	it('accepts what Python float() accepts', () => {
		const bvh = parse_bvh(text.replace('OFFSET 15.735700 0.000000 0.000000', 'OFFSET 1_5.7357 +0. -.0e0'), FILE);
		expect(Array.from(bvh.offsets.slice(6, 9))).toEqual([15.7357, 0, -0]);
	});
});

describe('number printing', () => {
	it('rounds exact ties to even like Python, not away from zero like toFixed', () => {
		expect(format_fixed(0.0078125, 6)).toBe('0.007812');
		expect(format_fixed(0.0234375, 6)).toBe('0.023438');
		expect(format_fixed(-0.0078125, 6)).toBe('-0.007812');
		expect(format_fixed(123.4567895, 6)).toBe('123.456789'); // not a tie in binary
		expect(format_fixed(1 / 30, 7)).toBe('0.0333333');
	});

	it('prints what the exact (25 more digits) rule prints, for values near and far from ties', () => {
		const exact = (value: number, digits: number): string => {
			const long = value.toFixed(digits + 25),
				cut = long.slice(0, long.length - 25);
			return long.endsWith('5' + '0'.repeat(24)) && Number(cut[cut.length - 1]) % 2 === 0 ? cut : value.toFixed(digits);
		};
		const next = rng(30),
			wrong: string[] = [];
		for (let i = 0; i < 20_000; i++) {
			const scale = 10 ** Math.floor(next() * 12 - 4),
				digits = i % 3 === 0 ? 7 : 6;
			const value =
				i % 4 === 0
					? (Math.floor(next() * 2 ** 20) + 0.5) / 2 ** Math.floor(3 + next() * 20) // dyadic: exact ties occur
					: (next() - 0.5) * scale;
			if (format_fixed(value, digits) !== exact(value, digits)) wrong.push(`${value} at ${digits}`);
		}
		expect(wrong).toEqual([]);
	});

	it('never prints negative zero', () => {
		expect(format_number(-1e-9)).toBe('0.000000');
		expect(format_number(-0)).toBe('0.000000');
		expect(format_number(-5e-7)).toBe('0.000000'); // just below the half in binary
		expect(format_number(-6e-7)).toBe('-0.000001');
	});
});
