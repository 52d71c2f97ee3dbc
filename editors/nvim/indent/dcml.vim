" DCML indentation, as `dcml fmt` lays a model out: no indentation inside a model; the continuation lines
" of a list line up under its first name (after `ACTION : `), those of an equation are indented by four
" spaces; an indented `//` line right below a trailing `//` comment lines up with it; block comments keep
" the indentation they were written with.
if exists('b:did_indent')
  finish
endif
let b:did_indent = 1

setlocal indentexpr=DcmlIndent(v:lnum)
setlocal indentkeys=0=BEGIN,0=END,o,O,!^F
setlocal nolisp nosmartindent nocindent
let b:undo_indent = 'setlocal indentexpr< indentkeys<'

if exists('*DcmlIndent')
  finish
endif

" The section keywords, in the core's order (SECTIONS in server/dcml/language/builtins.py);
" tests/test_one_source.py keeps them equal.
let s:sections = ['PACKAGE', 'ACTION', 'PARAM', 'CONST', 'CONFIG', 'VAR']
" INDENT of the formatter (server/dcml/language/formatter.py).
let s:indent = 4

function! s:Group(lnum, col) abort
  return synIDattr(synID(a:lnum, a:col, 0), 'name')
endfunction

function! s:InComment(lnum, col) abort
  return s:Group(a:lnum, a:col) =~# 'Comment'
endfunction

" The code of a line without its comments (by the syntax groups when highlighting is on).
function! s:Code(lnum) abort
  let line = getline(a:lnum)
  if !exists('g:syntax_on')
    return substitute(line, '//.*$', '', '')
  endif
  let code = ''
  for col in range(1, strlen(line))
    if !s:InComment(a:lnum, col)
      let code .= line[col - 1]
    endif
  endfor
  return code
endfunction

" The column (in characters, as `dcml fmt` counts) of a `//` comment on line lnum, or -1.
function! s:LineCommentColumn(lnum) abort
  let line = getline(a:lnum)
  let start = 0
  while 1
    let at = stridx(line, '//', start)
    if at < 0
      return -1
    endif
    if !exists('g:syntax_on') || s:Group(a:lnum, at + 1) ==# 'dcmlLineComment'
      return strchars(strpart(line, 0, at))
    endif
    let start = at + 1
  endwhile
endfunction

" The first word of the statement that line lnum continues.
function! s:StatementHead(lnum) abort
  let words = ''
  let l = a:lnum - 1
  while l > 0
    let code = s:Code(l)
    if code =~# '^\s*BEGIN\>'
      let words = substitute(code, '^\s*BEGIN\>\s*\h\=\w*', '', '') . ' ' . words
      break
    endif
    let semi = strridx(code, ';')
    if semi >= 0
      let words = strpart(code, semi + 1) . ' ' . words
      break
    endif
    let words = code . ' ' . words
    let l -= 1
  endwhile
  return matchstr(words, '^\s*\zs\h\w*')
endfunction

function! DcmlIndent(lnum) abort
  let line = getline(a:lnum)
  " Inside a block comment: keep the user's indentation.
  if exists('g:syntax_on') && s:InComment(a:lnum, 1) && line !~# '^\s*/[/*]'
    return -1
  endif
  if line =~# '^\s*\(BEGIN\|END\)\>'
    return 0
  endif
  " An indented `//` line below a trailing `//` comment continues it.
  if line =~# '^\s\+//' && a:lnum > 1
    let column = s:LineCommentColumn(a:lnum - 1)
    if column > 0
      return column
    endif
  endif
  " The previous line with code, skipping blank and comment-only lines.
  let prev = prevnonblank(a:lnum - 1)
  while prev > 0 && s:Code(prev) =~# '^\s*$'
    let prev = prevnonblank(prev - 1)
  endwhile
  if prev == 0
    return 0
  endif
  let code = s:Code(prev)
  " A statement ends with `;`; a model starts with `BEGIN Name`.
  if code =~# ';\s*$' || code =~# '^\s*BEGIN\>'
    return 0
  endif
  let head = s:StatementHead(a:lnum)
  return index(s:sections, head) >= 0 ? strlen(head) + 3 : s:indent
endfunction
