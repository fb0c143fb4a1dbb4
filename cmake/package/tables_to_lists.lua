-- pandoc Lua filter for ctracc.yaml(5) (cmake/CtraccPackage.cmake): docs/CONFIG.md's wide
-- key tables become definition lists, which a terminal's 80 columns can set (as tables,
-- groff cannot fit their cells and warns on every long one). Each row: the first cell as the
-- term; the others as "Header: text" lines, the last header's text as a paragraph of its own.

local function cell_inlines(cell)
  local blocks = cell.contents
  local inlines = pandoc.List()
  for _, b in ipairs(blocks) do
    if b.content then inlines:extend(b.content) end
  end
  return inlines
end

function Table(t)
  local headers = {}
  if t.head and t.head.rows and t.head.rows[1] then
    for i, c in ipairs(t.head.rows[1].cells) do headers[i] = pandoc.utils.stringify(c.contents) end
  end
  local items = pandoc.List()
  for _, body in ipairs(t.bodies) do
    for _, row in ipairs(body.body) do
      local cells = row.cells
      local term = cell_inlines(cells[1])
      local definition = pandoc.List()
      for i = 2, #cells do
        local text = cell_inlines(cells[i])
        if #text > 0 then
          local line = pandoc.List()
          if headers[i] and headers[i] ~= "" and i < #cells then
            line:insert(pandoc.Emph(pandoc.Str(headers[i] .. ":")))
            line:insert(pandoc.Space())
          end
          line:extend(text)
          definition:insert(pandoc.Para(line))
        end
      end
      items:insert({term, {definition}})
    end
  end
  return pandoc.DefinitionList(items)
end
