"""The strict YAML loader: every malformed or hostile file ends in the caller's error, with line."""

import pytest

from wbc.errors import InvalidInputError
from wbc.yaml_io import MAX_ALIASES, MAX_DEPTH, FieldReader, load_mapping


class FileError(InvalidInputError):
    pass


def load(tmp_path, data: bytes, **kwargs):
    p = tmp_path / "f.yaml"
    p.write_bytes(data)
    return load_mapping(p, lambda message: FileError(f"f.yaml: {message}"), **kwargs)


BOMB = (b'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
        + "".join(f"{n}: &{n} [{','.join(['*' + p] * 9)}]\n"
                  for p, n in zip("abcdef", "bcdefg", strict=True)).encode())

BAD = [
    (b"a: \xff\xfe\n", r"not UTF-8 text \(byte 0xff at line 1\)"),
    (b"", r"the file is empty"),
    (b"# only a comment\n", r"the file is empty"),
    (b"- 1\n- 2\n", r"expected a YAML mapping of fields at the top level, got a list"),
    (b"a: !!float a\n", r"line 1, column 4: 'a' is not a number"),
    (b"a: !!bool x\n", r"line 1, column 4: 'x' is not true or false"),
    (b"a: !!timestamp x\n", r"line 1, column 4: 'x' is not a date"),
    (b"a: !!int\n", r"line 1, column 4: '' is not an integer"),
    (b"a: !!int [1]\n", r"expects an integer, got a list"),
    (b"a: 1" + b"0" * 400 + b"\n", r"out of range"),
    (b"a: " + b"9" * 5000 + b"\n", r"is not an integer"),
    (b"a: " + b"[" * 500 + b"]" * 500 + b"\n", rf"nested deeper than {MAX_DEPTH} levels"),
    (b"task: 1\nname: x\ntask: 2\n", r"line 3, column 1: duplicate key 'task' \(first at line 1, "
                                     r"again at line 3\)"),
    (BOMB, r"holds more than [\d,]+ values once aliases"),
    (b"a: &x 1\nb: [" + b",".join([b"*x"] * (MAX_ALIASES + 1)) + b"]\n",
     rf"more than {MAX_ALIASES} aliases"),
    (b"a: !!python/object/apply:os.system [ls]\n", r"could not determine a constructor"),
    (b"? [a]\n: 1\n", r"a list or mapping cannot be a key"),
    (b"a: \x00\n", r"line 1: character U\+0000 is not allowed"),
    (b"a: 1\n---\nb: 2\n", r"expected a single document"),
    (b"a: [1, 2\n", r"not valid YAML: line \d+, column \d+"),
    (b"a: " + b"x" * 70_000 + b"\n", r"a value of 70000 characters"),
]


@pytest.mark.parametrize("data,message", BAD, ids=[f"bad{i}" for i in range(len(BAD))])
def test_bad_files_raise_the_callers_error_with_the_reason(tmp_path, data, message):
    with pytest.raises(FileError, match=message):
        load(tmp_path, data)


def test_size_bound_and_missing_file(tmp_path):
    with pytest.raises(FileError, match="larger than 100 bytes"):
        load(tmp_path, b"a: " + b"1" * 200, max_bytes=100)
    with pytest.raises(FileError, match="file not found"):
        load_mapping(tmp_path / "nope.yaml", FileError)
    with pytest.raises(FileError, match="is a folder"):
        load_mapping(tmp_path, FileError)


def test_floats_without_a_dot_merge_keys_and_few_aliases_are_accepted(tmp_path):
    doc = load(tmp_path, b"dt: 1e-3\nx: 1.5e3\ny: -2E+2\nz: 1_000\nw: 0.5\n"
                         b"base: &b {k: 1}\nother: {<<: *b, j: 2}\nsame: [*b, *b]\n")
    assert doc["dt"] == 0.001 and doc["x"] == 1500.0 and doc["y"] == -200.0
    assert doc["z"] == 1000 and isinstance(doc["z"], int) and doc["w"] == 0.5
    assert doc["other"] == {"k": 1, "j": 2} and doc["same"] == [{"k": 1}, {"k": 1}]
    assert load(tmp_path, b"\xef\xbb\xbfa: 1\n") == {"a": 1}  # a UTF-8 byte-order mark is fine


def test_field_reader_names_the_field_and_suggests_keys():
    r = FieldReader(lambda where, message: FileError(f"{where}: {message}"))
    with pytest.raises(FileError, match=r"sim\.dtt: unknown key \(did you mean 'dt'\?\)"):
        r.mapping({"dtt": 1}, "sim", {"dt", "seed"})
    with pytest.raises(FileError, match=r"x: expected a number in \[0, 1\], got 2"):
        r.number(2, "x", 0.0, 1.0)
    with pytest.raises(FileError, match=r"x: expected a number, got true"):
        r.number(True, "x")
    with pytest.raises(FileError, match=r"v: expected 2 numbers in \[-10, 10\], got \[1, 11\]"):
        r.vector([1, 11], "v", 2, bound=10.0)
    with pytest.raises(FileError, match=r"n: expected at most 3 characters, got 4"):
        r.string("abcd", "n", max_len=3)
    with pytest.raises(FileError, match=r"l: expected at most 2 entries, got 3"):
        r.items([1, 2, 3], "l", 2)
    with pytest.raises(FileError, match=r"i: expected an integer in \[0, 5\], got 1.0"):
        r.integer(1.0, "i", 0, 5)


def test_a_set_value_is_read_under_the_file_limits():
    from wbc.errors import InvalidInputError
    from wbc.overrides import parse_assignment

    assert parse_assignment("world.objects.box_1.pose.0=1.5") == ("world.objects.box_1.pose.0",
                                                                   1.5)
    levels = ["&l0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]"] + [
        f"&l{k} [{', '.join([f'*l{k - 1}'] * 10)}]" for k in range(1, 8)]
    with pytest.raises(InvalidInputError, match="--set"):
        parse_assignment("description=[" + ", ".join(levels) + "]")  # 10^8 values once expanded
