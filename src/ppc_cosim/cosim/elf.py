"""Just enough of an ELF64 little-endian reader for ``ppc-cosim build``.

Two questions are asked of shared libraries: where in the file an exported
function's code starts (:func:`symbol_file_offset`, to patch pythonfmu's
binary) and what a library needs from the dynamic loader
(:func:`dynamic_dependencies`: its ``DT_NEEDED`` names and its
``DT_RUNPATH``/``DT_RPATH`` folders, to vendor a library's closure). The
layouts are those of the System V ABI (Elf64_Ehdr, Elf64_Phdr, Elf64_Shdr,
Elf64_Sym, Elf64_Dyn).
"""

from __future__ import annotations

import struct
from pathlib import Path

from ..errors import PpcCosimError

__all__ = ["dynamic_dependencies", "symbol_file_offset"]

_PT_LOAD, _PT_DYNAMIC = 1, 2
_SHT_DYNSYM = 11
_DT_NULL, _DT_NEEDED, _DT_STRTAB, _DT_RPATH, _DT_RUNPATH = 0, 1, 5, 15, 29


def _check_header(data: bytes, what: str) -> None:
    if data[:4] != b"\x7fELF" or data[4] != 2 or data[5] != 1:
        raise PpcCosimError(f"{what} is not a 64-bit little-endian ELF file")


def _segments(data: bytes) -> list[tuple[int, int, int, int]]:
    """(p_type, p_offset, p_vaddr, p_filesz) of every program header."""
    (e_phoff,) = struct.unpack_from("<Q", data, 0x20)
    e_phentsize, e_phnum = struct.unpack_from("<HH", data, 0x36)
    rows = []
    for i in range(e_phnum):
        header = struct.unpack_from("<IIQQQQ", data, e_phoff + i * e_phentsize)
        rows.append((header[0], header[2], header[3], header[5]))
    return rows


def _file_offset(data: bytes, vaddr: int) -> int:
    """The file offset of virtual address ``vaddr`` (through the PT_LOAD segment holding it)."""
    for p_type, p_offset, p_vaddr, p_filesz in _segments(data):
        if p_type == _PT_LOAD and p_vaddr <= vaddr < p_vaddr + p_filesz:
            return vaddr - p_vaddr + p_offset
    raise PpcCosimError(f"address {vaddr:#x} lies in no loadable segment")


def _c_string(data: bytes, offset: int) -> str:
    return data[offset : data.index(b"\0", offset)].decode()


def symbol_file_offset(data: bytes, name: str) -> tuple[int, int]:
    """(file offset, size in bytes) of the symbol ``name`` of the dynamic symbol table (.dynsym)."""
    _check_header(data, "the binary")
    (e_shoff,) = struct.unpack_from("<Q", data, 0x28)
    e_shentsize, e_shnum = struct.unpack_from("<HH", data, 0x3A)
    sections = [struct.unpack_from("<IIQQQQIIQQ", data, e_shoff + i * e_shentsize) for i in range(e_shnum)]
    for _, sh_type, _, _, sh_offset, sh_size, sh_link, _, _, sh_entsize in sections:
        if sh_type != _SHT_DYNSYM:
            continue
        strings = sections[sh_link][4]
        for k in range(sh_size // sh_entsize):
            st_name, _, _, st_shndx, st_value, st_size = struct.unpack_from(
                "<IBBHQQ", data, sh_offset + k * sh_entsize
            )
            if st_shndx and _c_string(data, strings + st_name) == name:
                return _file_offset(data, st_value), st_size
    raise PpcCosimError(f"the binary defines no dynamic symbol {name}")


def dynamic_dependencies(path: Path) -> tuple[list[str], list[str]]:
    """(DT_NEEDED names, RUNPATH or RPATH folders with ``$ORIGIN`` replaced) of a shared library."""
    data = path.read_bytes()
    _check_header(data, str(path))
    dynamic = [(off, size) for kind, off, _, size in _segments(data) if kind == _PT_DYNAMIC]
    if not dynamic:
        return [], []
    offset, size = dynamic[0]
    entries = [struct.unpack_from("<qQ", data, offset + i) for i in range(0, size, 16)]
    entries = entries[: next((i for i, (tag, _) in enumerate(entries) if tag == _DT_NULL), len(entries))]
    strtab = _file_offset(data, next(value for tag, value in entries if tag == _DT_STRTAB))
    needed = [_c_string(data, strtab + value) for tag, value in entries if tag == _DT_NEEDED]
    runpath = [_c_string(data, strtab + value) for tag, value in entries if tag == _DT_RUNPATH]
    if not runpath:  # the loader ignores DT_RPATH when DT_RUNPATH is present
        runpath = [_c_string(data, strtab + value) for tag, value in entries if tag == _DT_RPATH]
    origin = str(path.parent)
    folders = [
        part.replace("$ORIGIN", origin).replace("${ORIGIN}", origin)
        for entry in runpath
        for part in entry.split(":")
        if part
    ]
    return needed, folders
