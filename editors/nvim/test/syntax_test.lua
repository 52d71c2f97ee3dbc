-- Syntax, filetype and indentation of the plugin, without a server. DCML_TEST_SPEC (JSON):
--   { out, syntax_file, columns_file, indent_files = { ... } }
-- For syntax_file: the syntax group at the first non-blank character of each line. For columns_file: the
-- group at every byte of each line. For each indent file: every code
-- line loses its indentation, `gg=G` re-indents, and the text is written to FILE.out.
local harness = dofile(vim.fn.fnamemodify(debug.getinfo(1, "S").source:sub(2), ":h") .. "/harness.lua")(60000)
local spec, report, finish = harness.spec, harness.report, harness.finish

local function in_comment(lnum, col)
  return vim.fn.synIDattr(vim.fn.synID(lnum, col, 1), "name"):find("Comment") ~= nil
end

local ok, err = xpcall(function()
  if spec.syntax_file then
    vim.cmd("edit " .. vim.fn.fnameescape(spec.syntax_file))
    report.filetype = vim.bo.filetype
    report.syntax = vim.bo.syntax
    report.commentstring = vim.bo.commentstring
    report.groups = {}
    for lnum = 1, vim.fn.line("$") do
      local text = vim.fn.getline(lnum)
      local col = (text:find("%S") or 1)
      table.insert(report.groups, { text, vim.fn.synIDattr(vim.fn.synID(lnum, col, 1), "name") })
    end
  end
  if spec.columns_file then
    vim.cmd("edit " .. vim.fn.fnameescape(spec.columns_file))
    report.columns = {}
    for lnum = 1, vim.fn.line("$") do
      local groups = {}
      for col = 1, #vim.fn.getline(lnum) do
        table.insert(groups, vim.fn.synIDattr(vim.fn.synID(lnum, col, 1), "name"))
      end
      table.insert(report.columns, groups)
    end
    vim.cmd("bwipeout!")
  end
  for _, file in ipairs(spec.indent_files or {}) do
    vim.cmd("edit " .. vim.fn.fnameescape(file))
    for lnum = 1, vim.fn.line("$") do
      -- Code lines lose their indentation; comment lines keep theirs.
      if not in_comment(lnum, 1) and not vim.fn.getline(lnum):find("^%s*/[/*]") then
        vim.fn.setline(lnum, (vim.fn.getline(lnum):gsub("^%s+", "")))
      end
    end
    vim.cmd("syntax sync fromstart")
    vim.cmd("normal! gg=G")
    vim.fn.writefile(vim.api.nvim_buf_get_lines(0, 0, -1, false), file .. ".out")
    vim.cmd("bwipeout!")
  end
end, debug.traceback)

report.lua_error = not ok and err or nil
finish(ok and 0 or 3)
